"""Compiling a world into MuJoCo: the model, and nothing written beside it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from rdlnav.world import BuiltWorld


def test_mujoco_warnings_leave_no_log_file(
    tiny_world: BuiltWorld, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    wall = 'rgba="0.62 0.62 0.66 1"'
    assert wall in tiny_world.xml
    odd = dataclasses.replace(tiny_world, xml=tiny_world.xml.replace(wall, 'rgba="nan 0 0 1"'))
    assert odd.compile().ngeom == tiny_world.compile().ngeom  # MuJoCo warns about the NaN
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
