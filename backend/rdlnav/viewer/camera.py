"""Where the follow camera stands: behind the robot, on its side of the wall, never across it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rdlnav.world import Route

__all__ = ["FollowCfg", "follow_view"]

Point = tuple[float, float, float]

# Candidate distances behind the robot, as fractions of back_m: the first whose eye and line of
# sight stay clear of the wall wins; if none does, the camera looks down from above the robot.
_PULL_IN = (1.0, 0.75, 0.5, 0.25)
_SIGHT_SAMPLES = (0.0, 0.25, 0.5, 0.75)
_OVERHEAD_ASIDE_M = 0.3  # a camera exactly above looks straight down, where "up" is undefined


@dataclass(frozen=True, kw_only=True)
class FollowCfg:
    """The follow camera's place relative to the robot, and how clear of the wall it keeps."""

    back_m: float = 3.2
    aside_m: float = 0.9  # to the side away from the wall
    up_m: float = 1.8
    ahead_m: float = 1.5  # the point looked at, ahead of the robot
    overhead_m: float = 4.0  # height above the robot when nothing behind it is clear
    wall_margin_m: float = 0.4


def _away_from_wall(route: Route, xy: np.ndarray, yaw: float) -> np.ndarray:
    """The unit vector across the robot's heading that points away from the wall."""
    left = np.array([-math.sin(yaw), math.cos(yaw)])
    _, d = route.project(np.stack([xy + 0.1 * left, xy - 0.1 * left]))
    return left if d[0] >= d[1] else -left


def follow_view(route: Route, position: Point, yaw: float, cfg: FollowCfg) -> tuple[Point, Point]:
    """(eye, look-at) for a robot at `position` heading `yaw` (radians).

    A function of the pose alone, so a robot put somewhere else takes the camera with it in one
    jump. The eye stands behind the robot and to the side away from the wall; where that place
    or the line of sight from it to the robot would be on the far side of the wall (at an inside
    corner, say) the camera comes closer and higher, up to a view from above the robot.
    """
    xy, z = np.array(position[:2], dtype=np.float64), float(position[2])
    ahead = np.array([math.cos(yaw), math.sin(yaw)])
    target = (*(xy + cfg.ahead_m * ahead), z)
    _, (robot_d,) = route.project(xy)
    clear = min(cfg.wall_margin_m, float(robot_d))
    aside = _away_from_wall(route, xy, yaw)
    if clear > 0:
        eyes = [xy - f * cfg.back_m * ahead + f * cfg.aside_m * aside for f in _PULL_IN]
        sight = np.array([e + t * (xy - e) for e in eyes for t in _SIGHT_SAMPLES])
        _, d = route.project(sight)
        ok = (d.reshape(len(eyes), -1) >= clear).all(axis=1)
        for f, eye, fine in zip(_PULL_IN, eyes, ok, strict=True):
            if fine:
                up = cfg.up_m + (1 - f) * (cfg.overhead_m - cfg.up_m)
                return (float(eye[0]), float(eye[1]), z + up), target
    eye = xy + _OVERHEAD_ASIDE_M * aside
    return (float(eye[0]), float(eye[1]), z + cfg.overhead_m), target
