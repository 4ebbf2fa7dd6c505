"""Pits and the robot: which pit a fall went into, the pits a run meets, the outer pits.

Falls are counted per run, so a controller that leaves the route meets fewer pits and falls
less for it; falls per pit met compare controllers that met different numbers. Outer pits lie
off the band the robot drives in: the expert never swerves for them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rdlnav.world.spec import WorldSpec

__all__ = [
    "FALL_NEAR_M",
    "PitEncounters",
    "falls_by_pit",
    "outer_pits",
    "pit_fallen_into",
    "pits_met",
]

FALL_NEAR_M = 1.0  # a fall this close to a pit's rim went into that pit
_ONCE_PER_PASS_STEPS = 25  # ~10 s: meeting the same pit again this soon is the same pass
_MAX_STEP_M = 1.0  # a step covers ~0.2 m along the route; more is a jump (a reset)


def pit_fallen_into(xy: np.ndarray, radii: np.ndarray, x: float, y: float) -> int | None:
    """The pit a fall at (x, y) went into: the nearest, if within 1 m of its rim; else None
    (a tip-over on a slope, say)."""
    if not len(radii):
        return None
    gap = np.hypot(xy[:, 0] - x, xy[:, 1] - y) - radii
    return int(gap.argmin()) if gap.min() <= FALL_NEAR_M else None


def _pit_arrays(spec: WorldSpec) -> tuple[np.ndarray, np.ndarray]:
    """The pits' centres (n, 2) and radii (n,)."""
    pits = spec.terrain.pits
    xy = np.array([(p.x, p.y) for p in pits], dtype=float).reshape(-1, 2)
    return xy, np.array([p.radius for p in pits], dtype=float)


class PitEncounters:
    """How many times a run met a pit: drove past it close by, or fell into it.

    Passing close by means crossing the pit's arc length along the route while no farther
    from its line (its distance from the wall) than its radius plus `margin_m`. A fall
    into a pit (within 1 m of its rim) counts as meeting it, unless it was just passed.
    """

    def __init__(self, world: Any, margin_m: float = 1.0) -> None:
        self._xy, self._r = _pit_arrays(world.spec)
        xy = self._xy
        self._s, self._offset = world.route.project(xy) if len(xy) else (xy[:, 0], xy[:, 0])
        self._length = world.route.length
        self._margin = margin_m
        self._last_s: float | None = None
        self._last_met: dict[int, int] = {}
        self.met = 0

    def _count(self, i: int, step: int) -> None:
        if step - self._last_met.get(i, -(10**9)) > _ONCE_PER_PASS_STEPS:
            self.met += 1
        self._last_met[i] = step

    def update(self, obs: Any, *, fell: bool) -> None:
        """Count the pits met in the step that led to `obs`; `fell`: a fall began in it."""
        if fell:
            pit = pit_fallen_into(self._xy, self._r, obs.pose.x, obs.pose.y)
            if pit is not None:
                self._count(pit, obs.step)
        last, self._last_s = self._last_s, obs.route_s
        if last is None or obs.reset or not len(self._r):
            return  # a reset moves the robot: the jump to it passes nothing
        gain = (obs.route_s - last + self._length / 2) % self._length - self._length / 2
        if not 0.0 < gain < _MAX_STEP_M:
            return
        ahead = (self._s - last) % self._length
        beside = np.abs(obs.wall_distance_m - self._offset) < self._r + self._margin
        for i in np.flatnonzero((ahead > 0) & (ahead <= gain) & beside):
            self._count(int(i), obs.step)


def outer_pits(spec: WorldSpec) -> list[bool]:
    """Which pits lie off the band the robot drives in: the ones the expert never swerves for."""
    from rdlnav.control import ExpertCfg
    from rdlnav.world.route import Route, expand_fillets

    pits = spec.terrain.pits
    if not pits:
        return []
    _, offsets = Route(expand_fillets(spec.route.points)).project([(p.x, p.y) for p in pits])
    swerves, desired = ExpertCfg().swerves_for, spec.route.desired_offset_m
    return [not swerves(o, p.radius, desired) for o, p in zip(offsets, pits, strict=True)]


def falls_by_pit(spec: WorldSpec, runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Runs' falls within 1 m of a pit's rim, split into pits on the path and outer pits:
    {"on_path", "outer", "elsewhere": counts, "pits": the set of pits fallen into}."""
    xy, radii = _pit_arrays(spec)
    outer = outer_pits(spec)
    out: dict[str, Any] = {"on_path": 0, "outer": 0, "elsewhere": 0, "pits": set()}
    for e in (e for r in runs for e in r.get("events", []) if e["kind"] == "falling"):
        pit = pit_fallen_into(xy, radii, e["x"], e["y"])
        if pit is None:
            out["elsewhere"] += 1
        else:
            out["pits"].add(pit)
            out["outer" if outer[pit] else "on_path"] += 1
    return out


def pits_met(
    spec: WorldSpec, by_controller: Mapping[str, Sequence[Mapping[str, Any]]]
) -> dict[str, dict[str, Any]]:
    """Per controller: pits met per run and the share of them fallen into (None if it met
    none). Controllers whose runs lack the pits-met count are left out."""
    out: dict[str, dict[str, Any]] = {}
    for kind, runs in by_controller.items():
        if not runs or not all("pits_met" in r for r in runs):
            continue
        met = sum(r["pits_met"] for r in runs)
        f = falls_by_pit(spec, runs)  # falls into pits only, not tip-overs elsewhere
        rate = (f["on_path"] + f["outer"]) / met if met else None
        out[kind] = {"per_run": met / len(runs), "fall_rate": rate}
    return out
