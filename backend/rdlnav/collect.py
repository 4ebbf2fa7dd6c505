"""Headless drives split into episodes, optionally recorded: what `rdlnav run`, `rdlnav collect`
and `rdlnav reproduce` share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rdlnav.control import Controller, RolloutResult, rollout
from rdlnav.data import Recorder
from rdlnav.sim import Observation, Simulation
from rdlnav.world import BuiltWorld

__all__ = ["DriveResult", "drive_episodes"]


@dataclass(kw_only=True)
class DriveResult:
    """Totals over all episodes, and per episode its id and frames (recorded) or steps."""

    totals: RolloutResult = field(default_factory=RolloutResult)
    episodes: list[dict[str, Any]] = field(default_factory=list)


def drive_episodes(
    world: BuiltWorld,
    make_controller: Callable[[int], Controller],
    *,
    steps: int,
    episode_steps: int | None = None,
    start: int = 0,
    recorder: Recorder | None = None,
    episode_info: dict[str, Any] | None = None,
    clean_labels: bool = False,
    on_step: Callable[[int], None] | None = None,
) -> DriveResult:
    """Drive `steps` control steps as episodes of `episode_steps`, episode k from start pose
    `start + k` with controller `make_controller(k)`.

    With a recorder each episode is recorded (`episode_info`: the keyword arguments of
    `Recorder.start` other than the control period). With `clean_labels`, frames are labelled
    with the controller's `last_clean` command (the expert's intention) while the command it
    applied, noise included, is kept beside it.
    """
    sim = Simulation(world)
    out = DriveResult()
    per_episode = episode_steps or steps
    done = 0
    try:
        while done < steps:
            n = min(per_episode, steps - done)
            k = len(out.episodes)
            controller = make_controller(k)
            if recorder is not None:
                recorder.start(control_period_s=sim.control_period_s, **(episode_info or {}))
            hook = _step_hook(controller, recorder, clean_labels, on_step, base=done)
            result = rollout(sim, controller, steps=n, start=start + k, on_step=hook)
            if recorder is not None:
                ep_id = recorder.episode_id
                out.episodes.append({"id": ep_id, "frames": recorder.stop()})
            else:
                out.episodes.append({"steps": n})
            out.totals.extend(result)
            done += n
    finally:
        if recorder is not None and recorder.recording:
            recorder.stop("interrupted")
        sim.close()
    return out


def _step_hook(
    controller: Controller,
    recorder: Recorder | None,
    clean_labels: bool,
    on_step: Callable[[int], None] | None,
    *,
    base: int,
) -> Callable[[Observation, float], None]:
    """What each step of an episode does: record the frame, report the overall step count."""

    def hook(obs: Observation, command: float) -> None:
        if recorder is not None:
            if clean_labels:
                recorder.add(obs, controller.last_clean, applied=command)
            else:
                recorder.add(obs, command)
        if on_step is not None:
            on_step(base + obs.step + 1)

    return hook
