"""Control steps of the live robot: begun with the driver's command, ended at the boundary.

Keyboard timing: a steering key pressed in the middle of a control step takes effect at once:
the step is relabelled with the new command and its target heading becomes the heading at the
step's start plus that command (`Simulation.relabel`). The heading loop turns the robot within
about a tenth of a second, so the step ends where a controller choosing that command at the
step's start would have ended it, and the recorded (observation, command) pair says exactly
that. Releasing a key takes effect at the next step, so a turn once begun is never undone.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from rdlnav.live.commands import KeyName
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.world_state import Run, WorldState
from rdlnav.sim import Observation

__all__ = ["Finish", "Show", "press_key", "replay_tick", "tick"]

Finish = Callable[[Observation, float, bool], None]
"""Called with each finished step: its observation, its command, whether a person drove it."""
Show = Callable[[Run, np.ndarray, np.ndarray, np.ndarray], None]
"""Called with a new camera view: the run, colour image, depth map and guideline cells."""

_RT_WINDOW_S = 3.0  # the real-time factor is measured over this much wall-clock time


def press_key(w: WorldState, keyboard: KeyboardController, key: KeyName) -> None:
    """A steering key went down: drive by keyboard, or take over from a model while held."""
    keyboard.press(key)
    if not w.model_driving and w.driver_name != "keyboard":
        w.controller, w.driver_name = keyboard, "keyboard"
    new = keyboard.command()
    if w.running and w.run.in_step and (new != w.sim.step_command or w.model_driving):
        w.sim.relabel(new)
        w.step_by_human = w.model_driving


def replay_tick(w: WorldState, dt: float, *, show: Show) -> bool:
    """Advance a replay by `dt`: show the recorded pose (and what the camera sees from it, at
    the camera's rate); whether that was the episode's last."""
    assert w.replay is not None
    qpos, over = w.replay.advance(dt, w.sim.control_period_s)
    w.sim.show_state(qpos)
    w.run.frame_due -= dt
    if w.run.frame_due <= 0 and not over:
        rgb, depth, features = w.sim.render_view()
        show(w.run, rgb, depth, features.guide_cells)
    return over


def tick(
    w: WorldState, dt: float, keyboard: KeyboardController, *, finish: Finish, show: Show
) -> None:
    """Advance the driven robot by `dt`, ending a control step where one is over."""
    run = w.run
    if not run.in_step:
        _begin(w, keyboard)
    w.sim.advance(dt)
    run.elapsed += dt
    if run.elapsed >= w.sim.control_period_s - 1e-9:
        _boundary(w, keyboard, finish, show)
    run.frame_due -= dt
    if run.frame_due <= 0:
        rgb, depth, features = w.sim.render_view()
        show(run, rgb, depth, features.guide_cells)
    now = time.monotonic()
    run.rt_window.append((now, w.sim.data.time))
    while run.rt_window and now - run.rt_window[0][0] > _RT_WINDOW_S:
        run.rt_window.popleft()


def _begin(w: WorldState, keyboard: KeyboardController) -> None:
    command = w.controller.act(w.run.obs)
    # A model keeps watching while a person holds a key, so its memory is current when it
    # resumes; the key's command is the one that drives.
    w.step_by_human = w.model_driving and bool(keyboard.held)
    if w.step_by_human:
        command = keyboard.command()
    w.sim.begin_step(command)
    w.run.in_step, w.run.elapsed = True, 0.0


def _boundary(w: WorldState, keyboard: KeyboardController, finish: Finish, show: Show) -> None:
    run = w.run
    _finish(run, run.obs, w.sim.step_command, w.step_by_human, finish)
    run.obs = w.sim.end_step()
    if run.obs.failures.needs_reset:
        _finish(run, run.obs, w.controller.act(run.obs), False, finish)
        run.obs = w.sim.recover()
    _begin(w, keyboard)  # the next step starts now, so a command is always in effect
    show(run, run.obs.rgb, run.obs.depth, run.obs.features.guide_cells)


def _finish(run: Run, obs: Observation, command: float, human: bool, finish: Finish) -> None:
    """A control step is over: count its failures and hand it on to be recorded."""
    run.steps += 1
    run.counts.add(obs.failures)
    finish(obs, command, human)
