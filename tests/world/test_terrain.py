"""Terrain heights: the paint band is smooth, pits and holes have their depth."""

from __future__ import annotations

import numpy as np
import pytest

from rdlnav.world import load_world
from rdlnav.world.terrain import _wall_distance
from tests.conftest import write_world


def test_wall_distance_matches_exact_projection(tiny_world) -> None:  # noqa: ANN001
    t = tiny_world.terrain
    dist = _wall_distance(tiny_world.route, t.x0, t.y0, t.resolution, t.shape)
    ny, nx = t.shape
    rng = np.random.default_rng(0)
    j, i = rng.integers(0, ny, 200), rng.integers(0, nx, 200)
    pts = np.column_stack([t.x0 + i * t.resolution, t.y0 + j * t.resolution])
    _, exact = tiny_world.route.project(pts)
    assert np.abs(dist[j, i] - np.abs(exact)).max() < 1.5 * t.resolution


def test_rough_ground_fades_out_by_the_wall_and_pits_have_depth(tmp_path) -> None:  # noqa: ANN001
    extra = (
        "roughness_amplitude = 0.05\n"
        "pits = [{x = 0.0, y = 7.0, radius = 0.8, depth = 0.6}]\n"
        "holes = [{x = -2.0, y = 6.5, radius = 0.2, depth = 0.08}]"
    )
    text = write_world(tmp_path, extra).read_text().replace("roughness_amplitude = 0.0\n", "")
    world = load_world(write_world(tmp_path, text=text))
    t = world.terrain
    assert abs(t.height_at(0.0, 4.0)) < 0.002  # on the wall line: no roughness under the paint
    assert np.ptp(t.nominal) > 0.04  # but rough farther out
    assert t.height_at(0.0, 7.0) == pytest.approx(t.height_at(0.0, 7.0, nominal=True) - 0.6)
    assert t.height_at(-2.0, 6.5) == pytest.approx(t.height_at(-2.0, 6.5, nominal=True) - 0.08)
