"""Drive a controller in a simulation for a number of steps: the loop every caller shares."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from rdlnav.control.base import Controller
from rdlnav.sim import FailureCounts, Observation, Simulation

__all__ = ["RolloutResult", "rollout"]

StepHook = Callable[[Observation, float], None]


@dataclass(kw_only=True)
class RolloutResult:
    """What a headless drive reports (the keys of `rdlnav run --json`)."""

    steps: int = 0
    distance_m: float = 0.0
    sim_s: float = 0.0
    failures: FailureCounts = field(default_factory=FailureCounts)
    path: list[tuple[float, float]] = field(default_factory=list)

    def extend(self, other: RolloutResult) -> None:
        """Add another drive's totals to these (one run split into episodes)."""
        self.steps += other.steps
        self.distance_m += other.distance_m
        self.sim_s += other.sim_s
        for key, n in other.failures.counts.items():
            self.failures.counts[key] += n
        self.path += other.path

    def as_dict(self) -> dict:
        return {
            "steps": self.steps,
            "distance_m": round(self.distance_m, 3),
            "sim_s": round(self.sim_s, 3),
            "failures": self.failures.as_dict(),
        }


def rollout(
    sim: Simulation,
    controller: Controller,
    *,
    steps: int,
    start: int = 0,
    on_step: StepHook | None = None,
) -> RolloutResult:
    """Reset at start pose `start` and drive `steps` control steps.

    Failures are counted on each observation a command is chosen for; `on_step` sees every
    (observation, command) pair, which is what the recorder stores.
    """
    controller.reset()
    obs = sim.reset(start)
    result = RolloutResult()
    for _ in range(steps):
        command = controller.act(obs)
        result.failures.add(obs.failures)
        result.path.append((obs.pose.x, obs.pose.y))
        if on_step is not None:
            on_step(obs, command)
        nxt = sim.step(command)
        if not nxt.reset:
            result.distance_m += math.hypot(nxt.pose.x - obs.pose.x, nxt.pose.y - obs.pose.y)
        result.sim_s += nxt.t - obs.t if not nxt.reset else sim.control_period_s
        result.steps += 1
        obs = nxt
    return result
