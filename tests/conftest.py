"""Shared fixtures: tiny worlds that build in milliseconds."""

from __future__ import annotations

from pathlib import Path

import pytest

import rdlnav  # noqa: F401  (chooses the GL backend before mujoco is imported)

TINY_WORLD = """
name = "tiny"
[terrain]
size = [16.0, 16.0]
resolution = 0.1
seed = 1
roughness_amplitude = 0.0
{extra_terrain}
[route]
points = [[-4, 4], [4, 4], [4, -4], [-4, -4], [-4, 4]]
desired_offset_m = 0.95
[[starts]]
s = 1.0
[[starts]]
s = 9.0
"""


def write_world(tmp_path: Path, extra_terrain: str = "", text: str | None = None) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(text if text is not None else TINY_WORLD.format(extra_terrain=extra_terrain))
    return path


@pytest.fixture
def tiny_world_path(tmp_path: Path) -> Path:
    return write_world(tmp_path)


@pytest.fixture
def tiny_world(tiny_world_path: Path):  # noqa: ANN201
    from rdlnav.world import load_world

    return load_world(tiny_world_path)
