"""Generated worlds: a seed in, a world of the same kind as the shipped ones out.

The route is a rectangle listed clockwise (the robot drives round the outside), with rounded
or chamfered corners, one bay cut into it, one protrusion standing out of it and one shallow
bend. Pits, holes, hills and start poses are placed along it by `rdlnav.world.placement`. The
same seed gives the same world on every machine: every choice comes from one seeded generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rdlnav.world.placement import Features, PlacementCfg, PlacementError, place_features
from rdlnav.world.route import Route, RouteError, check_vertices, expand_fillets
from rdlnav.world.spec import (
    FailureSpec,
    GuidelineSpec,
    RouteSpec,
    TerrainSpec,
    WorldSpec,
)

__all__ = ["GENERATED_PREFIX", "MAX_SEED", "GenerateCfg", "generate_world"]

GENERATED_PREFIX = "gen:"
MAX_SEED = 2**31 - 1
_MAX_TRIES = 200

Vertex = tuple[float, float, float]
Range = tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class GenerateCfg:
    """The ranges a generated world is drawn from; the defaults match the shipped worlds."""

    length_m: Range = (130.0, 200.0)
    width_m: Range = (36.0, 50.0)
    height_m: Range = (24.0, 32.0)
    corner_radii_m: tuple[float, ...] = (0.0, 3.0, 4.0, 4.5, 6.0)
    chamfer_prob: float = 0.25
    chamfer_m: Range = (4.0, 6.0)
    chamfer_radius_m: float = 3.0
    bay_width_m: Range = (7.5, 10.0)
    bay_depth_m: Range = (5.0, 7.0)
    bay_radius_m: tuple[float, ...] = (1.5, 2.0)
    protrusion_width_m: Range = (5.5, 7.5)
    protrusion_depth_m: Range = (4.0, 6.0)
    protrusion_radius_m: float = 1.5
    bend_depth_m: Range = (2.5, 4.0)
    bend_run_m: Range = (3.0, 5.0)
    bend_middle_m: Range = (4.0, 7.0)
    bend_radius_m: float = 5.0
    # Straight wall kept between a feature's rounding and a corner's (m).
    feature_clearance_m: float = 2.0
    terrain_margin_m: float = 7.0
    placement: PlacementCfg = field(default_factory=PlacementCfg)


@dataclass(frozen=True)
class _Edge:
    """One side of the rectangle: from corner a to corner b, with its inward normal."""

    a: np.ndarray
    b: np.ndarray

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.b - self.a)))

    @property
    def u(self) -> np.ndarray:
        return (self.b - self.a) / self.length

    @property
    def inward(self) -> np.ndarray:
        u = self.u
        return np.array([u[1], -u[0]])  # right of travel: the inside of a clockwise route


def generate_world(seed: int, cfg: GenerateCfg | None = None) -> WorldSpec:
    """The generated world of `seed` (0 to MAX_SEED), validated; the same seed, the same world."""
    if not 0 <= seed <= MAX_SEED:
        raise ValueError(f"a world seed is a whole number from 0 to {MAX_SEED}, got {seed}")
    cfg = cfg or GenerateCfg()
    rng = np.random.default_rng(seed)
    for _ in range(_MAX_TRIES):
        points = _route_points(rng, cfg)
        if points is None:
            continue
        route = Route(expand_fillets(points))
        if not cfg.length_m[0] <= route.length <= cfg.length_m[1]:
            continue
        try:
            features = place_features(rng, route, points, cfg.placement)
        except PlacementError:
            continue
        return _assemble(seed, points, route, features, cfg)
    raise RuntimeError(f"no valid world for seed {seed} in {_MAX_TRIES} tries")


def _route_points(rng: np.random.Generator, cfg: GenerateCfg) -> list[Vertex] | None:
    """The closed vertex list of one candidate route, or None where its features do not fit."""
    w, h = rng.uniform(*cfg.width_m), rng.uniform(*cfg.height_m)
    corners = [np.array(c) for c in ((-w / 2, h / 2), (w / 2, h / 2), (w / 2, -h / 2))]
    corners.append(np.array((-w / 2, -h / 2)))
    edges = [_Edge(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    shapes = [_corner(rng, cfg) for _ in range(4)]
    kinds = list(rng.permutation(["bay", "protrusion", "bend", "plain"]))
    points: list[Vertex] = []
    for i, edge in enumerate(edges):
        points.extend(_corner_vertices(edges[i - 1], edge, shapes[i]))
        room = (_reach(shapes[i]), _reach(shapes[(i + 1) % 4]))
        feature = _feature(rng, cfg, str(kinds[i]), edge, room)
        if feature is None:
            return None
        points.extend(feature)
    points = [(round(x, 2), round(y, 2), r) for x, y, r in points]
    points.append(points[0])
    try:
        check_vertices(points)
        expand_fillets(points)
    except RouteError:
        return None
    return points


def _corner(rng: np.random.Generator, cfg: GenerateCfg) -> tuple[float, float]:
    """A corner of the rectangle as (chamfer length, radius); chamfer 0 is a plain corner."""
    if rng.random() < cfg.chamfer_prob:
        return float(rng.uniform(*cfg.chamfer_m)), cfg.chamfer_radius_m
    return 0.0, float(rng.choice(cfg.corner_radii_m))


def _reach(shape: tuple[float, float]) -> float:
    """How far along each side a corner's rounding or chamfer takes up (m)."""
    chamfer, radius = shape
    if chamfer:
        return chamfer + radius * math.tan(math.pi / 8)
    return radius


def _corner_vertices(before: _Edge, after: _Edge, shape: tuple[float, float]) -> list[Vertex]:
    """The vertices of the corner where `before` ends and `after` starts."""
    chamfer, radius = shape
    c = after.a
    if not chamfer:
        return [(float(c[0]), float(c[1]), radius)]
    p, q = c - before.u * chamfer, c + after.u * chamfer
    return [(float(p[0]), float(p[1]), radius), (float(q[0]), float(q[1]), radius)]


def _feature(
    rng: np.random.Generator, cfg: GenerateCfg, kind: str, edge: _Edge, room: tuple[float, float]
) -> list[Vertex] | None:
    """The vertices of a bay, protrusion or bend along `edge` (none for plain), or None."""
    if kind == "plain":
        return []
    if kind == "bend":
        run, mid = rng.uniform(*cfg.bend_run_m), rng.uniform(*cfg.bend_middle_m)
        depth = rng.uniform(*cfg.bend_depth_m) * rng.choice([-1.0, 1.0])
        steps = [(0.0, 0.0), (run, depth), (mid, 0.0), (run, -depth)]
        radii = [cfg.bend_radius_m] * 4
        pad = cfg.bend_radius_m * math.tan(math.atan2(abs(depth), run) / 2)
    elif kind == "bay":
        width, depth = rng.uniform(*cfg.bay_width_m), rng.uniform(*cfg.bay_depth_m)
        r = float(rng.choice(cfg.bay_radius_m))
        steps, radii = [(0.0, 0.0), (0.0, depth), (width, 0.0), (0.0, -depth)], [0.0, r, r, 0.0]
        pad = 0.0
    else:
        width, depth = rng.uniform(*cfg.protrusion_width_m), rng.uniform(*cfg.protrusion_depth_m)
        r = cfg.protrusion_radius_m
        steps, radii = [(0.0, 0.0), (0.0, -depth), (width, 0.0), (0.0, depth)], [r, 0.0, 0.0, r]
        pad = r
    span = sum(along for along, _ in steps)
    # A rounding takes up to half of each segment beside it: keep both halves long enough.
    lo = 2 * max(room[0], pad) + cfg.feature_clearance_m
    hi = edge.length - 2 * max(room[1], pad) - cfg.feature_clearance_m - span
    if hi <= lo:
        return None
    p = edge.a + edge.u * rng.uniform(lo, hi)
    out: list[Vertex] = []
    for (along, inward), r in zip(steps, radii, strict=True):
        p = p + edge.u * along + edge.inward * inward
        out.append((float(p[0]), float(p[1]), float(r)))
    return out


def _assemble(
    seed: int, points: list[Vertex], route: Route, features: Features, cfg: GenerateCfg
) -> WorldSpec:
    """The world spec of a route and its placed features."""
    lo, hi = route.vertices.min(axis=0), route.vertices.max(axis=0)
    size = [round(float(v) + 2 * cfg.terrain_margin_m, 1) for v in hi - lo]
    center = [round(float(v), 2) for v in (lo + hi) / 2]
    terrain = TerrainSpec(
        size=tuple(size),
        center=tuple(center),
        seed=seed,
        roughness_amplitude=0.035,
        roughness_scale=0.35,
        hills=features.hills,
        holes=features.holes,
        pits=features.pits,
    )
    return WorldSpec(
        name=f"gen-{seed}",
        description=(
            f"Generated world {GENERATED_PREFIX}{seed}: a {route.length:.0f} m route with a bay, "
            "a protrusion and a bend; pits past corners and in pairs, holes, hills."
        ),
        terrain=terrain,
        route=RouteSpec(points=[_vertex(p) for p in points]),
        guideline=GuidelineSpec(),
        starts=features.starts,
        failures=FailureSpec(),
    )


def _vertex(p: Vertex) -> tuple[float, float] | tuple[float, float, float]:
    """[x, y] for a sharp corner, [x, y, r] for a rounded one."""
    return (p[0], p[1]) if p[2] == 0 else (p[0], p[1], p[2])
