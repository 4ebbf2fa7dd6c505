"""One run of the evaluation protocol: a headless drive from one start pose, failures counted.

A run is `steps` control steps from one start pose, with its own simulation and controller, so
it is a pure function of its spec and the code: any executor (the local process pool, a Ray
task on another machine) gives the same numbers for the same spec.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from rdlnav.evaluation.pits import PitEncounters

__all__ = ["EVENT_KEYS", "RunSpec", "run_one"]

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
        """The spec as plain JSON values."""
        return asdict(self)


def _controller(spec: RunSpec, world: Any) -> Any:
    """The run's driver: the expert, or the model in the folder `spec.model`."""
    from rdlnav.learning.drivers import MODEL_PREFIX, make_controller

    folder = Path(spec.model)
    name = spec.model if spec.model == "expert" else MODEL_PREFIX + spec.model
    return make_controller(
        name, world, models_dir=folder.parent, seed=spec.seed, noise=spec.noise, mode=spec.mode
    )


class _Events:
    """The step hook of a run: where each failure event begins, and the pits met."""

    def __init__(self, world: Any) -> None:
        self.events: list[dict[str, Any]] = []
        self.pits = PitEncounters(world)
        self._active = dict.fromkeys(EVENT_KEYS, False)

    def __call__(self, obs: Any, _command: float) -> None:
        flags = obs.failures.as_dict()
        self.pits.update(obs, fell=flags["falling"] and not self._active["falling"])
        for key in EVENT_KEYS:
            if flags[key] and not self._active[key]:
                x, y = round(obs.pose.x, 3), round(obs.pose.y, 3)
                self.events.append({"step": obs.step, "kind": key, "x": x, "y": y})
            self._active[key] = flags[key]


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Drive one run; returns its world's name, failure counts, distance, pits met, path and
    events."""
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
    hook = _Events(world)
    try:
        result = rollout(sim, controller, steps=spec.steps, start=spec.start, on_step=hook)
    finally:
        sim.close()
    path = [[round(x, 3), round(y, 3)] for x, y in result.path[::PATH_EVERY]]
    return result.as_dict() | {
        "run": spec.index,
        "world": world.spec.name,
        "start": spec.start,
        "seed": spec.seed,
        "pits_met": hook.pits.met,
        "events": hook.events,
        "path": path,
        "wall_s": round(time.perf_counter() - t0, 2),
        "pid": os.getpid(),  # which process ran it (local pool or a Ray worker)
    }
