"""Pits, holes, hills and start poses placed along a route, as in the shipped worlds.

Every feature is placed at an arc length s and a distance from the wall, and kept only where
the wall nearest to it is the one it was placed beside. Each pit keeps the stretch of route
where a robot swings round it (its keep-out) to itself, so no two swings overlap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rdlnav.world.route import Route
from rdlnav.world.spec import Circle, Hill, StartSpec

__all__ = ["Corner", "Features", "PlacementCfg", "PlacementError", "corners_of", "place_features"]

Range = tuple[float, float]


class PlacementError(ValueError):
    """The features do not fit along this route; the generator draws another."""


@dataclass(frozen=True, kw_only=True)
class PlacementCfg:
    """Counts, sizes and distances of the features; the defaults match the shipped worlds."""

    path_pits: int = 6
    past_sharp_pits: int = 3  # of which placed first, just past sharp convex corners
    path_offset_m: Range = (1.05, 1.15)
    path_radius_m: Range = (0.6, 0.75)
    path_depth_m: Range = (0.6, 0.7)
    past_sharp_m: Range = (2.8, 3.2)  # a pit this far past a sharp convex corner's apex
    past_curve_m: Range = (2.5, 5.0)  # ... or this far past the end of any other corner
    pairs: int = 3
    pair_gap_m: float = 4.4
    outer_offset_m: float = 2.05
    outer_radius_m: float = 0.45
    pair_path_offset_m: float = 1.05
    pair_path_radius_m: float = 0.55
    pair_depth_m: float = 0.6
    far_offset_m: Range = (2.9, 3.0)
    far_radius_m: float = 0.9
    far_depth_m: float = 0.7
    # A pit keeps this much route before its near rim and after its far rim to itself (m).
    keepout_before_m: float = 4.0
    keepout_after_m: float = 1.5
    hole_step_m: Range = (6.0, 10.0)
    hole_radii_m: tuple[float, ...] = (0.13, 0.16, 0.2, 0.26)
    hole_offset_m: Range = (0.7, 1.28)
    hole_depth_m: Range = (0.05, 0.087)
    hole_clearance_m: float = 0.8  # between a hole's rim and a pit's
    gentle_hills: int = 4
    gentle_offset_m: Range = (3.5, 5.5)
    gentle_radius_m: Range = (4.0, 6.0)
    gentle_height_m: Range = (0.35, 0.5)
    dip_prob: float = 0.5  # a shallow dip beside the route, as in the Train world
    dip_offset_m: float = 3.1
    dip_radius_m: float = 4.0
    dip_height_m: float = -0.3
    steep_hills: int = 4
    steep_offset_m: Range = (5.6, 6.6)
    steep_radius_m: Range = (1.3, 1.4)
    steep_height_m: Range = (1.3, 1.4)
    starts: int = 7
    start_clear_before_m: float = 4.5  # no start this close before a pit's near rim
    start_corner_clear_m: float = 1.5  # nor this close to a sharp corner


@dataclass(frozen=True, kw_only=True)
class Corner:
    """A vertex of the route: arc length of its apex, turn (degrees, + left), radius, reach."""

    s: float
    turn_deg: float
    radius: float
    reach: float

    @property
    def sharp_convex(self) -> bool:
        return self.radius == 0 and self.turn_deg <= -60


def corners_of(route: Route, points: Sequence[Sequence[float]]) -> list[Corner]:
    """The corners of a closed vertex list (first vertex repeated) along its filleted route."""
    v = np.array([p[:2] for p in points[:-1]], dtype=np.float64)
    s, _ = route.project(v)
    out = []
    for i, p in enumerate(points[:-1]):
        a, b = v[i] - v[i - 1], v[(i + 1) % len(v)] - v[i]
        turn = math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b))
        r = float(p[2]) if len(p) > 2 else 0.0
        reach = r * math.tan(abs(turn) / 2)
        out.append(Corner(s=float(s[i]), turn_deg=math.degrees(turn), radius=r, reach=reach))
    return out


@dataclass(frozen=True, kw_only=True)
class Features:
    """What is placed along a route."""

    pits: list[Circle]
    holes: list[Circle]
    hills: list[Hill]
    starts: list[StartSpec]


class _Layout:
    """The route, its corners and the stretches the pits placed so far keep to themselves."""

    def __init__(self, route: Route, corners: list[Corner]) -> None:
        self.route = route
        self.corners = corners
        self.taken: list[tuple[float, float]] = []

    def wrap(self, s: float) -> float:
        return s % self.route.length

    def take(self, lo: float, hi: float) -> None:
        """Keep the stretch from lo to hi for the pit just placed."""
        self.taken.append((self.wrap(lo), self.wrap(lo) + hi - lo))

    def free(self, lo: float, hi: float) -> bool:
        """Is the stretch from lo to hi (hi > lo, any wrap) clear of every taken one?"""
        length = self.route.length
        return all(
            (lo - a) % length > (b - a) and (a - lo) % length > (hi - lo) for a, b in self.taken
        )

    def straight(self, lo: float, hi: float, min_turn_deg: float = 20.0) -> bool:
        """Does the stretch from lo to hi miss every corner turning more than min_turn_deg?"""
        length = self.route.length
        for c in self.corners:
            if abs(c.turn_deg) < min_turn_deg:
                continue
            a = c.s - c.reach - 0.5
            if (lo - a) % length <= 2 * c.reach + 1.0 or (a - lo) % length <= hi - lo:
                return False
        return True

    def at(self, s: float, offset: float) -> tuple[float, float] | None:
        """The point `offset` from the wall at s, or None where another wall is nearer."""
        x, y, _ = self.route.pose_at(self.wrap(s), offset)
        x, y = round(x, 2), round(y, 2)  # world files give positions to the centimetre
        ps, pd = self.route.project(np.array([[x, y]]))
        half = self.route.length / 2
        along = (float(ps[0]) - self.wrap(s) + half) % self.route.length - half
        if abs(float(pd[0]) - offset) > 0.02 or abs(along) > 0.5:
            return None
        return x, y

    def pit(self, s: float, offset: float, radius: float, depth: float) -> Circle | None:
        """A pit at (s, offset), or None where another wall is nearer."""
        xy = self.at(s, offset)
        if xy is None:
            return None
        return Circle(x=xy[0], y=xy[1], radius=radius, depth=round(depth, 2))


def place_features(
    rng: np.random.Generator, route: Route, points: Sequence[Sequence[float]], cfg: PlacementCfg
) -> Features:
    """Pits, holes, hills and start poses for a route."""
    layout = _Layout(route, corners_of(route, points))
    first = _path_pits(rng, layout, cfg, _past_corners(rng, layout, cfg), cfg.past_sharp_pits)
    pits = [*first, *_pairs(rng, layout, cfg), *_far_pit(rng, layout, cfg)]
    more = cfg.path_pits - len(first)
    pits += _path_pits(rng, layout, cfg, _elsewhere(rng, layout, cfg), more)
    if len(pits) < cfg.path_pits + 2 * cfg.pairs + 1:
        raise PlacementError(f"room for {len(pits)} pits")
    return Features(
        pits=pits,
        holes=_holes(rng, layout, cfg, pits),
        hills=_hills(rng, layout, cfg),
        starts=_starts(rng, layout, cfg, pits),
    )


def _pairs(rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg) -> list[Circle]:
    """Outer pit, then a pit on the path pair_gap_m on; both on one straight stretch."""
    out: list[Circle] = []
    for _ in range(100):
        if len(out) == 2 * cfg.pairs:
            return out
        s0 = float(rng.uniform(0, layout.route.length))
        s1 = s0 + cfg.pair_gap_m
        lo = s0 - cfg.outer_radius_m - cfg.keepout_before_m
        hi = s1 + cfg.pair_path_radius_m + cfg.keepout_after_m
        if not (layout.free(lo, hi) and layout.straight(s0 - 2.0, s1 + 2.0)):
            continue
        outer = layout.pit(s0, cfg.outer_offset_m, cfg.outer_radius_m, cfg.pair_depth_m)
        path = layout.pit(s1, cfg.pair_path_offset_m, cfg.pair_path_radius_m, cfg.pair_depth_m)
        if outer and path:
            layout.take(lo, hi)
            out += [outer, path]
    raise PlacementError(f"room for {len(out) // 2} of {cfg.pairs} pairs of pits")


def _far_pit(rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg) -> list[Circle]:
    """One big pit beyond the admissible band, on a straight stretch."""
    for _ in range(100):
        s = float(rng.uniform(0, layout.route.length))
        r = cfg.far_radius_m
        lo, hi = s - r - cfg.keepout_before_m, s + r + cfg.keepout_after_m
        if not (layout.free(lo, hi) and layout.straight(s - r - 1.0, s + r + 1.0)):
            continue
        pit = layout.pit(s, round(rng.uniform(*cfg.far_offset_m), 2), r, cfg.far_depth_m)
        if pit:
            layout.take(lo, hi)
            return [pit]
    raise PlacementError("no room for the far pit")


def _past_corners(rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg) -> list[float]:
    """Arc lengths just past sharp convex corners, where a pit comes into view late."""
    spots = [c.s + rng.uniform(*cfg.past_sharp_m) for c in layout.corners if c.sharp_convex]
    return list(rng.permutation(spots))


def _elsewhere(rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg) -> list[float]:
    """Arc lengths past the other corners and bends, then random ones on straights."""
    spots = [
        c.s + c.reach + rng.uniform(*cfg.past_curve_m)
        for c in layout.corners
        if abs(c.turn_deg) >= 20 and not c.sharp_convex
    ]
    return [*rng.permutation(spots), *rng.uniform(0, layout.route.length, size=200)]


def _path_pits(
    rng: np.random.Generator,
    layout: _Layout,
    cfg: PlacementCfg,
    spots: list[float],
    count: int,
) -> list[Circle]:
    """Up to `count` pits on the path at the first of `spots` where they fit."""
    out: list[Circle] = []
    for s in spots:
        if len(out) == count:
            break
        r = round(float(rng.uniform(*cfg.path_radius_m)) * 20) / 20
        lo, hi = s - r - cfg.keepout_before_m, s + r + cfg.keepout_after_m
        if not (layout.free(lo, hi) and layout.straight(s - r - 0.3, s + r + 0.3)):
            continue
        offset = round(float(rng.uniform(*cfg.path_offset_m)), 2)
        pit = layout.pit(s, offset, r, float(rng.uniform(*cfg.path_depth_m)))
        if pit:
            layout.take(lo, hi)
            out.append(pit)
    return out


def _holes(
    rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg, pits: list[Circle]
) -> list[Circle]:
    """Small holes near the path every few metres, clear of the pits."""
    out: list[Circle] = []
    s = float(rng.uniform(1.0, 4.0))
    while s < layout.route.length - 2.0:
        r = float(rng.choice(cfg.hole_radii_m))
        xy = layout.at(s, round(float(rng.uniform(*cfg.hole_offset_m)), 2))
        depth = round(float(rng.uniform(*cfg.hole_depth_m)), 3)
        clear = xy is not None and all(
            math.hypot(xy[0] - p.x, xy[1] - p.y) >= p.radius + r + cfg.hole_clearance_m
            for p in pits
        )
        if xy is not None and clear:
            out.append(Circle(x=xy[0], y=xy[1], radius=r, depth=depth))
            s += float(rng.uniform(*cfg.hole_step_m))
        else:
            s += 1.0  # try just past a pit or a corner
    return out


def _hills(rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg) -> list[Hill]:
    """Gentle hills along the route (and maybe a dip), steep ones farther out."""
    gentle = (cfg.gentle_offset_m, cfg.gentle_radius_m, cfg.gentle_height_m)
    steep = (cfg.steep_offset_m, cfg.steep_radius_m, cfg.steep_height_m)
    out = _hill_row(rng, layout, cfg.gentle_hills, *gentle, phase=0.0)
    out += _hill_row(rng, layout, cfg.steep_hills, *steep, phase=0.5)
    if rng.random() < cfg.dip_prob:
        dip = ((cfg.dip_offset_m,) * 2, (cfg.dip_radius_m,) * 2, (cfg.dip_height_m,) * 2)
        out += _hill_row(rng, layout, 1, *dip, phase=0.25)
    return out


def _hill_row(
    rng: np.random.Generator,
    layout: _Layout,
    count: int,
    offset: Range,
    radius: Range,
    height: Range,
    *,
    phase: float = 0.0,
) -> list[Hill]:
    """`count` hills spread evenly along the route, each where its own wall is the nearest."""
    out = []
    for i in range(count):
        for _ in range(20):
            s = layout.route.length * (i + phase + rng.uniform(0.1, 0.9)) / count
            xy = layout.at(s, float(rng.uniform(*offset)))
            if xy is not None:
                r, h = (round(float(rng.uniform(*v)), 2) for v in (radius, height))
                out.append(Hill(x=xy[0], y=xy[1], radius=r, height=h))
                break
    return out


def _starts(
    rng: np.random.Generator, layout: _Layout, cfg: PlacementCfg, pits: list[Circle]
) -> list[StartSpec]:
    """Start poses spread along the route, each clear of pits and of sharp corners."""
    length = layout.route.length
    s_pits, _ = layout.route.project(np.array([(p.x, p.y) for p in pits]))
    blocked = [(float(s) - p.radius - cfg.start_clear_before_m, float(s) + p.radius + 1.0)
               for s, p in zip(s_pits, pits, strict=True)]
    blocked += [(c.s - cfg.start_corner_clear_m, c.s + cfg.start_corner_clear_m)
                for c in layout.corners if c.radius == 0]
    shift = float(rng.uniform(0.5, 3.0))
    out = []
    for k in range(cfg.starts):
        s = shift + length * k / cfg.starts
        for _ in range(int(length / 0.5)):
            if not any((s - a) % length < b - a for a, b in blocked):
                out.append(StartSpec(s=round(layout.wrap(s), 1)))
                break
            s += 0.5
        else:
            raise PlacementError("no room for a start pose clear of pits and corners")
    return out
