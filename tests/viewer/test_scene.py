"""The 3D view's static scene: the guideline lies on the ground beside the wall, the ground
reaches the horizon without a seam."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rdlnav.viewer.ground import skirt_mesh, terrain_mesh
from rdlnav.viewer.scene import guideline_mesh, wall_mesh
from rdlnav.world import BuiltWorld, load_world
from rdlnav.world.route import offset_curve
from tests.conftest import write_world

# A hill on the route's corner, so "on the ground" means something other than z = 0.
HILL = "hills = [{ x = 4, y = 4, radius = 3, height = 0.6 }]"


@pytest.fixture
def hilly(tmp_path: Path) -> BuiltWorld:
    return load_world(write_world(tmp_path, extra_terrain=HILL))


def test_guideline_runs_along_the_route_beside_the_wall(hilly: BuiltWorld) -> None:
    g = hilly.spec.guideline
    ribbon = guideline_mesh(hilly.compile()).vertices
    near = offset_curve(hilly.route, g.offset_m - g.width_m / 2)
    far = offset_curve(hilly.route, g.offset_m + g.width_m / 2)
    expected = np.vstack([near, far])
    assert np.allclose(ribbon[:, :2].min(axis=0), expected.min(axis=0), atol=0.01)
    assert np.allclose(ribbon[:, :2].max(axis=0), expected.max(axis=0), atol=0.01)
    _, d = hilly.route.project(ribbon[:, :2])
    assert d.min() > g.offset_m - g.width_m / 2 - 0.01
    assert d.max() < g.offset_m + g.width_m / 2 + 0.01


def test_guideline_lies_on_the_ground(hilly: BuiltWorld) -> None:
    ribbon = guideline_mesh(hilly.compile()).vertices
    ground = np.array([hilly.terrain.height_at(x, y) for x, y, _ in ribbon])
    assert np.ptp(ground) > 0.3  # the hill is under part of it
    above = ribbon[:, 2] - ground
    assert above.min() >= 0.0
    assert above.max() < 0.03


def test_wall_stands_on_the_route(tiny_world: BuiltWorld) -> None:
    wall = wall_mesh(tiny_world.compile()).vertices
    _, d = tiny_world.route.project(wall[:, :2])
    thickness = tiny_world.spec.route.wall_thickness
    # Each box overlaps the next by half a thickness, which shows past a corner.
    assert d.max() < thickness / 2 + 0.01
    assert d.min() > -2 * thickness


def test_ground_reaches_the_horizon_without_a_seam(hilly: BuiltWorld) -> None:
    terrain, skirt = terrain_mesh(hilly), skirt_mesh(hilly)
    xmin, ymin, _ = terrain.vertices.min(axis=0)
    xmax, ymax, _ = terrain.vertices.max(axis=0)
    sx, sy = skirt.vertices[:, 0], skirt.vertices[:, 1]
    assert sx.min() < xmin - 300 and sx.max() > xmax + 300
    assert sy.min() < ymin - 300 and sy.max() > ymax + 300
    assert (skirt.face_normals[:, 2] > 0).all()  # seen from above, not culled away
    assert (terrain.face_normals[:, 2] > 0).all()
    on_terrain = (sx >= xmin) & (sx <= xmax) & (sy >= ymin) & (sy <= ymax)
    border = {tuple(v) for v in np.round(terrain.vertices, 5)}
    # Where the two meet they share vertices (height included); nothing of the skirt lies over
    # the terrain, whose pits stay open.
    shared = [tuple(v) in border for v in np.round(skirt.vertices[on_terrain], 5)]
    assert len(shared) > 0 and all(shared)
    inside = (sx > xmin) & (sx < xmax) & (sy > ymin) & (sy < ymax)
    assert not inside.any()


def test_a_pit_at_one_border_leaves_the_opposite_border_plain(tmp_path: Path) -> None:
    pit = "pits = [{ x = 7.6, y = 0, radius = 1.2, depth = 0.5 }]"
    world = load_world(write_world(tmp_path, extra_terrain=pit))
    mesh = terrain_mesh(world)
    x, y = mesh.vertices[:, 0], mesh.vertices[:, 1]
    colours = mesh.visual.vertex_colors[:, :3].astype(int)
    left = x == x.min()
    beside, far = left & (np.abs(y) < 1), left & (np.abs(y) > 5)
    assert np.abs(colours[beside].mean(axis=0) - colours[far].mean(axis=0)).max() < 5
    right = x == x.max()
    assert colours[right & (np.abs(y) < 0.5)].mean() < colours[far].mean() - 20  # the pit shows
