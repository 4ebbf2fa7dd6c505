"""The noiseless expert along a recorded track: the command it would give at each recorded pose.

The labeler shows it beside the recorded labels, so that a person sees where a demonstration
departs from the expert.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rdlnav.control.expert import ExpertCfg, ExpertController
from rdlnav.world import BuiltWorld

__all__ = ["TrackPoint", "expert_track"]


@dataclass(frozen=True, kw_only=True)
class TrackPoint:
    """Where one recorded frame put the robot: position (m), heading (degrees), route place."""

    x: float
    y: float
    yaw_deg: float
    route_s: float
    wall_distance_m: float


def expert_track(
    world: BuiltWorld, points: Iterable[TrackPoint], cfg: ExpertCfg | None = None
) -> list[float]:
    """The noiseless expert's command at every point, in order."""
    expert = ExpertController(world, cfg)
    return [
        expert.command_at(
            x=p.x, y=p.y, yaw_deg=p.yaw_deg, route_s=p.route_s, wall_distance_m=p.wall_distance_m
        )
        for p in points
    ]
