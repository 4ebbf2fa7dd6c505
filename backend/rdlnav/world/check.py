"""Checks of a valid world's layout that the file format alone cannot make."""

from __future__ import annotations

import numpy as np

from rdlnav.world.route import Route, expand_fillets
from rdlnav.world.spec import Circle, WorldSpec

__all__ = ["world_problems"]

_ROBOT_HALF_WIDTH_M = 0.25


def _under_wall(name: str, circles: list[Circle], route: Route) -> list[str]:
    """Pits or holes that reach under the wall or lie behind it."""
    if not circles:
        return []
    s, d = route.project(np.array([(c.x, c.y) for c in circles]))
    out = []
    for i, (c, si, di) in enumerate(zip(circles, s, d, strict=True)):
        if di < c.radius:
            where = "lies behind the wall" if di < 0 else "reaches under the wall"
            out.append(f"terrain.{name}[{i}] at s = {si:.1f} m {where} ({di:.2f} m from it)")
    return out


def world_problems(spec: WorldSpec) -> list[str]:
    """What is wrong with a world a robot is to drive: each problem names the key."""
    route = Route(expand_fillets(spec.route.points))
    t = spec.terrain
    out = _under_wall("pits", t.pits, route) + _under_wall("holes", t.holes, route)
    for i, start in enumerate(spec.starts):
        offset = start.offset_m or spec.route.desired_offset_m
        x, y, _ = route.pose_at(start.s, offset)
        _, d = route.project(np.array([[x, y]]))
        if not spec.failures.near_m <= float(d[0]) <= spec.failures.far_m:
            out.append(
                f"starts[{i}] at s = {start.s} m is {float(d[0]):.2f} m from the wall, outside "
                f"the admissible band ({spec.failures.near_m} to {spec.failures.far_m} m)"
            )
        for j, pit in enumerate(t.pits):
            if np.hypot(x - pit.x, y - pit.y) < pit.radius + _ROBOT_HALF_WIDTH_M:
                out.append(f"starts[{i}] at s = {start.s} m puts the robot in terrain.pits[{j}]")
    return out
