"""The evaluation protocol of SPEC section 4: independent runs on a world, failures counted.

A run is one headless drive of `steps` control steps from one start pose. Runs are independent
(each its own simulation and controller), so they spread over worker processes; each is
deterministic given its spec, which is what makes an evaluation repeatable and lets another
executor (issue 7's Ray) reproduce it run for run.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from rdlnav.sim.failures import FAILURE_KEYS

__all__ = [
    "PitEncounters",
    "RunSpec",
    "default_workers",
    "pit_fallen_into",
    "run_many",
    "run_one",
    "summarize",
]

# Failures drawn on the trajectory figure, each at the step where an event of it begins.
EVENT_KEYS = ("falling", "lost_trajectory", "too_near_wall")
PATH_EVERY = 2  # keep every 2nd pose of a run's path (0.4 s apart): ample for a figure


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """Everything one run depends on; a run is a pure function of its spec and the code."""

    model: str  # "expert" or a model folder path
    world: str  # a world file path
    index: int  # the run's number within its evaluation
    start: int  # start pose index in the world (wrapped)
    seed: int  # the controller's seed (the expert's noise; learned models ignore it)
    steps: int
    mode: str | None = None  # output mode override for learned models
    noise: float = 0.0  # expert only

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _controller(spec: RunSpec, world: Any) -> Any:
    if spec.model == "expert":
        from rdlnav.control import ExpertCfg, ExpertController

        return ExpertController(world, ExpertCfg(noise=spec.noise), seed=spec.seed)
    from rdlnav.learning import load_controller

    return load_controller(Path(spec.model), Path(spec.model).parent, mode=spec.mode)


def pit_fallen_into(xy: np.ndarray, radii: np.ndarray, x: float, y: float) -> int | None:
    """The pit a fall at (x, y) went into: the nearest, if within 1 m of its rim; else None
    (a tip-over on a slope, say)."""
    if not len(radii):
        return None
    gap = np.hypot(xy[:, 0] - x, xy[:, 1] - y) - radii
    return int(gap.argmin()) if gap.min() <= 1.0 else None


class PitEncounters:
    """How many times a run met a pit: drove past it close by, or fell into it.

    Falls are counted per run, so a controller that leaves the route meets fewer pits and
    falls less for it; falls per pit met compare controllers that met different numbers.
    Passing close by means crossing the pit's arc length along the route while no farther
    from its line (its distance from the wall) than its radius plus `margin_m`. A fall
    into a pit (within 1 m of its rim) counts as meeting it, unless it was just passed.
    """

    def __init__(self, world: Any, margin_m: float = 1.0) -> None:
        pits = world.spec.terrain.pits
        xy = np.array([(p.x, p.y) for p in pits], dtype=float).reshape(-1, 2)
        self._xy, self._r = xy, np.array([p.radius for p in pits], dtype=float)
        self._s, self._offset = world.route.project(xy) if len(xy) else (xy[:, 0], xy[:, 0])
        self._length = world.route.length
        self._margin = margin_m
        self._last_s: float | None = None
        self._last_met: dict[int, int] = {}
        self.met = 0

    def _count(self, i: int, step: int) -> None:
        if step - self._last_met.get(i, -(10**9)) > 25:  # ~10 s: once per pass
            self.met += 1
        self._last_met[i] = step

    def update(self, obs: Any, *, fell: bool) -> None:
        if fell:
            pit = pit_fallen_into(self._xy, self._r, obs.pose.x, obs.pose.y)
            if pit is not None:
                self._count(pit, obs.step)
        last, self._last_s = self._last_s, obs.route_s
        if last is None or obs.reset or not len(self._r):
            return  # a reset moves the robot: the jump to it passes nothing
        gain = (obs.route_s - last + self._length / 2) % self._length - self._length / 2
        if not 0.0 < gain < 1.0:  # a step covers ~0.2 m; more is a jump
            return
        ahead = (self._s - last) % self._length
        beside = np.abs(obs.wall_distance_m - self._offset) < self._r + self._margin
        for i in np.flatnonzero((ahead > 0) & (ahead <= gain) & beside):
            self._count(int(i), obs.step)


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Drive one run; returns its failure counts, distance, pits met, path and events."""
    import torch

    from rdlnav.control import rollout
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    # One thread: inference on a 24-unit network gains nothing from more, and the same thread
    # count everywhere keeps the float results, and so the whole run, identical across workers.
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    world = load_world(spec.world)
    sim = Simulation(world)
    controller = _controller(spec, world)
    events: list[dict[str, Any]] = []
    active = dict.fromkeys(EVENT_KEYS, False)
    pits = PitEncounters(world)

    def hook(obs: Any, _command: float) -> None:
        flags = obs.failures.as_dict()
        pits.update(obs, fell=flags["falling"] and not active["falling"])
        for key in EVENT_KEYS:
            if flags[key] and not active[key]:
                events.append(
                    {
                        "step": obs.step,
                        "kind": key,
                        "x": round(obs.pose.x, 3),
                        "y": round(obs.pose.y, 3),
                    }
                )
            active[key] = flags[key]

    try:
        result = rollout(sim, controller, steps=spec.steps, start=spec.start, on_step=hook)
    finally:
        sim.close()
    path = [[round(x, 3), round(y, 3)] for x, y in result.path[::PATH_EVERY]]
    return result.as_dict() | {
        "run": spec.index,
        "start": spec.start,
        "seed": spec.seed,
        "pits_met": pits.met,
        "events": events,
        "path": path,
        "wall_s": round(time.perf_counter() - t0, 2),
        "pid": os.getpid(),  # which process ran it (local pool or a Ray worker)
    }


def default_workers(n_runs: int) -> int:
    """One worker per core, no more than there are runs."""
    return max(1, min(n_runs, os.cpu_count() or 1))


def run_many(
    specs: Sequence[RunSpec],
    *,
    workers: int | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every spec, `workers` at a time in spawned processes; results in spec order.

    With one worker the runs go one after another in this process (no pool to start, and the
    only choice inside a daemonic job process). With RDLNAV_RAY_ADDRESS set, each run is one
    task on that Ray cluster instead (`workers` is then the cluster's business).
    """
    from rdlnav.settings import get_settings

    address = get_settings().ray_address
    if address:
        from rdlnav.evaluation.ray_runs import run_on_ray

        return run_on_ray(specs, address=address, on_done=on_done)
    workers = workers or default_workers(len(specs))
    results: list[dict[str, Any] | None] = [None] * len(specs)
    if workers <= 1 or len(specs) <= 1:
        for i, spec in enumerate(specs):
            results[i] = run_one(spec)
            if on_done:
                on_done(results[i])  # type: ignore[arg-type]
        return results  # type: ignore[return-value]
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(run_one, spec): i for i, spec in enumerate(specs)}
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if on_done:
                on_done(results[i])  # type: ignore[arg-type]
    return results  # type: ignore[return-value]


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    n = len(values)
    if n == 0:
        return 0.0, 0.0
    mean = sum(values) / n
    # Sample standard deviation (n - 1), the spread between runs that the claim is judged by.
    var = sum((v - mean) ** 2 for v in values) / (n - 1) if n > 1 else 0.0
    return mean, math.sqrt(var)


def summarize(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean and sample standard deviation over runs of each failure count, the distance, the
    steps and (where every run has it) the pits met."""
    mean: dict[str, Any] = {"failures": {}}
    std: dict[str, Any] = {"failures": {}}
    for key in FAILURE_KEYS:
        m, s = _mean_std([r["failures"][key] for r in runs])
        mean["failures"][key], std["failures"][key] = round(m, 3), round(s, 3)
    for key in ("distance_m", "steps", "pits_met"):
        if not all(key in r for r in runs):
            continue  # pits_met: runs stored before it was counted
        m, s = _mean_std([r[key] for r in runs])
        mean[key], std[key] = round(m, 3), round(s, 3)
    return {"mean": mean, "std": std}
