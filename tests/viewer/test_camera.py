"""The follow camera stays on the robot's side of the wall, at inside corners and after a jump."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rdlnav.viewer.camera import FollowCfg, follow_view
from rdlnav.world import BuiltWorld, load_world
from tests.conftest import TINY_WORLD, write_world

# The tiny square listed the other way round: the robot drives inside it, so every corner is an
# inside corner, where a camera straight behind the robot stands across the previous wall.
INSIDE = TINY_WORLD.format(extra_terrain="").replace(
    "[[-4, 4], [4, 4], [4, -4], [-4, -4], [-4, 4]]", "[[-4, 4], [-4, -4], [4, -4], [4, 4], [-4, 4]]"
)
CFG = FollowCfg()


@pytest.fixture
def inside(tmp_path: Path) -> BuiltWorld:
    return load_world(write_world(tmp_path, text=INSIDE))


def _poses(world: BuiltWorld, offset: float) -> list[tuple[float, float, float]]:
    """Poses every 10 cm along the route, `offset` from the wall, facing along it.

    Near an inside corner such a pose can lie on the next wall; those are left out.
    """
    route = world.route
    poses = [route.pose_at(s, offset) for s in np.arange(0.0, route.length, 0.1)]
    _, d = route.project(np.array([p[:2] for p in poses]))
    return [p for p, di in zip(poses, d, strict=True) if di > 0.1]


def _on_robots_side(world: BuiltWorld, x: float, y: float, yaw: float) -> tuple[float, float]:
    """Signed wall distances of the robot and of the eye placed for it."""
    eye, _ = follow_view(world.route, (x, y, 0.1), yaw, CFG)
    _, d = world.route.project(np.array([[x, y], eye[:2]]))
    return float(d[0]), float(d[1])


def test_straight_behind_would_cross_the_wall_here(inside: BuiltWorld) -> None:
    """The case the placement exists for: right after an inside corner."""
    x, y, yaw = inside.route.pose_at(0.5, 0.95)
    behind = (x - CFG.back_m * math.cos(yaw), y - CFG.back_m * math.sin(yaw))
    _, (d,) = inside.route.project(np.array(behind))
    assert d < 0


@pytest.mark.parametrize("offset", [0.3, 0.95, 1.8])
def test_eye_is_on_the_robots_side_all_along_the_route(inside: BuiltWorld, offset: float) -> None:
    for x, y, yaw in _poses(inside, offset):
        robot, eye = _on_robots_side(inside, x, y, yaw)
        assert eye >= min(CFG.wall_margin_m, robot) - 1e-9, (x, y, yaw)


def test_line_of_sight_stays_on_the_robots_side(inside: BuiltWorld) -> None:
    for x, y, yaw in _poses(inside, 0.95):
        eye, _ = follow_view(inside.route, (x, y, 0.1), yaw, CFG)
        sight = np.linspace(eye[:2], (x, y), 20)
        _, d = inside.route.project(sight)
        assert d.min() > 0, (x, y, yaw)


def test_robot_facing_back_still_has_the_camera_on_its_side(inside: BuiltWorld) -> None:
    """Driving the wrong way round, the wall is on the robot's left: the camera moves right."""
    for x, y, yaw in _poses(inside, 0.95):
        robot, eye = _on_robots_side(inside, x, y, yaw + math.pi)
        assert eye >= min(CFG.wall_margin_m, robot) - 1e-9, (x, y, yaw)
    x, y, yaw = inside.route.pose_at(4.0, 0.95)
    back = yaw + math.pi
    eye, _ = follow_view(inside.route, (x, y, 0.1), back, CFG)
    left = (eye[0] - x) * -math.sin(back) + (eye[1] - y) * math.cos(back)
    assert left == pytest.approx(-CFG.aside_m)


def test_on_a_straight_it_follows_from_behind_and_aside(tiny_world: BuiltWorld) -> None:
    x, y, yaw = tiny_world.route.pose_at(4.0, 0.95)  # mid-side, heading +x, wall on the right
    eye, target = follow_view(tiny_world.route, (x, y, 0.1), yaw, CFG)
    assert eye == pytest.approx((x - CFG.back_m, y + CFG.aside_m, 0.1 + CFG.up_m))
    assert target == pytest.approx((x + CFG.ahead_m, y, 0.1))


def test_a_jump_takes_the_camera_with_the_robot(inside: BuiltWorld) -> None:
    """A supervisor reset moves the robot to another start; the eye lands near it at once."""
    for s_from, s_to in [(2.0, 17.0), (30.0, 0.5)]:
        follow_view(inside.route, (*inside.route.pose_at(s_from, 0.95)[:2], 0.1), 0.0, CFG)
        x, y, yaw = inside.route.pose_at(s_to, 0.95)
        eye, _ = follow_view(inside.route, (x, y, 0.1), yaw, CFG)
        reach = math.hypot(CFG.back_m, CFG.aside_m)
        assert math.hypot(eye[0] - x, eye[1] - y) <= reach + 1e-9
