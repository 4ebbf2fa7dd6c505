"""The RGB-D camera: depth in metres agrees with mj_ray; the field of view is the Kinect's."""

from __future__ import annotations

import cv2
import mujoco
import numpy as np
import pytest

from rdlnav.perception import PerceptionCfg, guideline_mask
from rdlnav.sim import Simulation
from rdlnav.world.build import GUIDELINE_GROUP


def test_field_of_view_matches_kinect(tiny_world) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    h, v = sim.camera.intrinsics.fov_deg
    assert (sim.camera.intrinsics.width, sim.camera.intrinsics.height) == (320, 240)
    assert h == pytest.approx(58.5, abs=0.05) and v == pytest.approx(46.6, abs=0.05)
    sim.close()


@pytest.mark.parametrize("start", [0, 1])
def test_depth_matches_mj_ray_between_half_and_five_metres(tiny_world, start: int) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    obs = sim.reset(start)
    for _ in range(8):  # drive on so that the wall and a corner are in view
        obs = sim.step(0.0)
    cam = sim.model.camera("kinect").id
    pos = sim.data.cam_xpos[cam].copy()
    rot = sim.data.cam_xmat[cam].reshape(3, 3)
    intr = sim.camera.intrinsics
    robot = sim.model.body("robot").id
    # Rays skip the painted guideline (mj_ray would test its mesh's convex hull), so pixels
    # showing paint are left out; everything else must agree to a centimetre.
    groups = np.ones(6, dtype=np.uint8)
    groups[GUIDELINE_GROUP] = 0
    paint = cv2.dilate(guideline_mask(obs.rgb, PerceptionCfg()).astype(np.uint8), np.ones((5, 5)))
    checked = 0
    for v in range(4, 240, 12):
        for u in range(4, 320, 16):
            local = intr.ray(u, v)
            world_dir = rot @ local
            geom = np.zeros(1, dtype=np.int32)
            # The local ray has a unit forward component, so the distance is the z-depth.
            z = mujoco.mj_ray(sim.model, sim.data, pos, world_dir, groups, 1, robot, geom)
            if not 0.5 <= z <= 5.0 or paint[v, u]:
                continue
            assert obs.depth[v, u] == pytest.approx(z, abs=0.01), (u, v)
            checked += 1
    assert checked > 100
    sim.close()


def test_terrain_beyond_the_depth_range_is_skipped_and_a_drive_by_the_wall_sees_the_same() -> None:
    """Tiles whose every point lies beyond the sensor's range are skipped: depth within range
    is the same as with them drawn, and so is every feature of an expert drive by the wall
    (far from the wall, a guideline beyond 7.3 m that far terrain hid can now show)."""
    from pathlib import Path

    from rdlnav.control import ExpertController
    from rdlnav.sim.camera import RGBDCamera
    from rdlnav.world import load_world

    world = load_world("train", worlds_dir=Path(__file__).parents[2] / "worlds")
    sim = Simulation(world)
    every_tile = RGBDCamera(world, sim.model)  # culls terrain at the view range alone
    expert = ExpertController(world)
    obs = sim.reset(0)
    fewer = 0
    for _ in range(40):
        obs = sim.step(expert.act(obs))
        rgb, depth = (a.copy() for a in sim.camera.capture(sim.data))
        drawn = sim.camera._scene.ngeom
        rgb_all, depth_all = every_tile.capture(sim.data)
        fewer += drawn < every_tile._scene.ngeom
        near = depth < sim.cfg.perception.depth_max_m
        assert np.array_equal(depth[near], depth_all[near])
        assert bool((depth_all[~near] >= sim.cfg.perception.depth_max_m).all())
        ours = sim.perception.compute(rgb, depth)
        assert np.array_equal(ours.vector, sim.perception.compute(rgb_all, depth_all).vector)
    assert fewer > 20, "the depth range should leave far tiles out of most frames"
    every_tile.close()
    sim.close()
