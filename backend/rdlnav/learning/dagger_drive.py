"""The two drives of a DAgger round: the model under the expert's watch, recorded, and the
model alone on the validation start poses, counted."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rdlnav.control import ExpertController, GatedController, TakeoverCfg, rollout
from rdlnav.control.takeover import GateMode
from rdlnav.data import Recorder
from rdlnav.learning.progress import Cancelled, StopCheck, never
from rdlnav.sim import Observation, Simulation
from rdlnav.world import BuiltWorld

__all__ = ["DriveOutcome", "drive_watched", "validate"]

# The failures a validation run reports, by their counters' names.
VAL_KEYS = ("falling", "too_near_wall", "lost_trajectory", "too_far_wall")


@dataclass(kw_only=True)
class DriveOutcome:
    """What one round's watched drive gave: the episodes recorded and the steps driven."""

    episode_ids: list[int] = field(default_factory=list)
    frames: int = 0
    steps: int = 0
    expert_steps: int = 0
    takeovers: int = 0
    reasons: dict[str, int] = field(default_factory=dict)


class _Watch:
    """The step hook of a watched drive: opens, fills and closes the episodes it records.

    "gated": each takeover is an episode of its own, the expert's commands as labels (the way
    the drive page records a person's takeover). "all": the whole drive is one episode,
    every frame labelled with the expert's command and the model's applied command kept.
    """

    def __init__(
        self, gated: GatedController, recorder: Recorder, info: dict[str, Any], out: DriveOutcome
    ) -> None:
        self.gated, self.recorder, self.info, self.out = gated, recorder, info, out

    def __call__(self, obs: Observation, command: float) -> None:
        g, rec, out = self.gated, self.recorder, self.out
        out.steps += 1
        record = g.mode == "all" or g.expert_driving
        if g.expert_driving:
            out.expert_steps += 1
            if g.gate.held == 1:
                out.takeovers += 1
                reason = str(g.gate.reason)
                out.reasons[reason] = out.reasons.get(reason, 0) + 1
        if not record:
            self.close()
            return
        if not rec.recording:
            out.episode_ids.append(rec.start(**self.info))
        rec.add(obs, g.expert_command, applied=command)

    def close(self) -> None:
        if self.recorder.recording:
            self.out.frames += self.recorder.stop()


def drive_watched(
    world: BuiltWorld,
    model: Callable[[], Any],
    *,
    recorder: Recorder,
    steps: int,
    episode_steps: int,
    starts: list[int],
    mode: GateMode,
    model_name: str,
    run_tag: str,
    takeover: TakeoverCfg,
    should_stop: StopCheck = never,
) -> DriveOutcome:
    """Drive `steps` steps as episodes of `episode_steps`, episode k from start pose
    `starts[k % len(starts)]`, the model (a new one from `model()` each episode) watched by
    the noiseless expert; record what `mode` asks for.

    A takeover's episode is tagged ["intervention", model_name, run_tag] and driven by the
    expert, as the drive page tags a person's; in "all" mode the model drove, and its episodes
    are tagged ["relabelled", model_name, run_tag].
    """
    sim = Simulation(world)
    out = DriveOutcome()
    gated_mode = mode == "gated"
    info = {
        "world": world.spec.name,
        "driver": "expert" if gated_mode else model_name,
        "control_period_s": sim.control_period_s,
        "operator": "rdlnav dagger",
        "tags": ["intervention" if gated_mode else "relabelled", model_name, run_tag],
        "notes": f"takeover while {model_name} drove" if gated_mode else "labels: the expert's",
    }
    try:
        k = 0
        while out.steps < steps:
            if should_stop():
                raise Cancelled
            gated = GatedController(model(), ExpertController(world), mode=mode, cfg=takeover)
            watch = _Watch(gated, recorder, info, out)
            n = min(episode_steps, steps - out.steps)
            rollout(sim, gated, steps=n, start=starts[k % len(starts)], on_step=watch)
            watch.close()
            k += 1
    finally:
        if recorder.recording:
            recorder.stop("interrupted")
        sim.close()
    return out


def validate(
    world: BuiltWorld,
    model: Callable[[], Any],
    *,
    starts: list[int],
    steps: int,
    should_stop: StopCheck = never,
) -> dict[str, Any]:
    """The model alone (no gate) for `steps` steps from each start pose: failures per run and
    their totals."""
    sim = Simulation(world)
    runs = []
    try:
        for start in starts:
            if should_stop():
                raise Cancelled
            r = rollout(sim, model(), steps=steps, start=start)
            f = r.failures.as_dict()
            runs.append({"start": start, "distance_m": round(r.distance_m, 1)} | {
                k: f[k] for k in VAL_KEYS
            })
    finally:
        sim.close()
    totals = {k: sum(r[k] for r in runs) for k in VAL_KEYS}
    return {"runs": runs, "steps": steps, **totals}
