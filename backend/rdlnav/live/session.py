"""The live session: the one thread that owns the simulation while the web app runs.

Web handlers, websocket messages and viser callbacks call `submit()` with a typed command; the
thread drains the queue every tick (20 ms of simulated time, paced to the wall clock), runs the
physics, and at each control-period boundary observes, asks the driver for a command and hands
the finished step to the recorder. Everything it shows the outside world is published as
immutable snapshots (`state`, `frame`, `poses`) that readers take without locks.

Keyboard timing: a steering key pressed in the middle of a control step takes effect at once:
the step is relabelled with the new command and its target heading becomes the heading at the
step's start plus that command (`Simulation.relabel`). The heading loop turns the robot within
about a tenth of a second, so the step ends where a controller choosing that command at the
step's start would have ended it, and the recorded (observation, command) pair says exactly
that. Releasing a key takes effect at the next step, so a turn once begun is never undone.
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from sqlalchemy import Engine, delete
from sqlmodel import Session

from rdlnav.control import Controller, ExpertController, RandomWalkController
from rdlnav.data import (
    Episode,
    Frame,
    Recorder,
    RecorderError,
    StorageError,
    driver_words,
    mark_interrupted,
    refused_write,
)
from rdlnav.learning import LearnedController, ModelError, load_controller
from rdlnav.live import commands as cmd
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.snapshots import CameraFrame, RobotPoses, depth_colormap, jpeg
from rdlnav.settings import get_settings
from rdlnav.sim import FailureCounts, Observation, SimCfg, Simulation
from rdlnav.world import BuiltWorld, WorldFileError, load_world

__all__ = ["DRIVERS", "LiveCfg", "LiveSession", "SessionError"]

log = logging.getLogger(__name__)

DRIVERS = ("keyboard", "expert", "random")
_ROBOT_BODIES = ("robot", "wheel_fl", "wheel_rl", "wheel_fr", "wheel_rr")


class SessionError(RuntimeError):
    """A command that cannot be carried out; the message says why."""


@dataclass(frozen=True, kw_only=True)
class LiveCfg:
    """How the live loop runs."""

    world: str = "train"
    tick_s: float = 0.02
    frame_hz: float = 6.0
    trail_every_s: float = 0.25
    trail_max: int = 4000
    sim: SimCfg = SimCfg()
    ready_timeout_s: float = 120.0


class LiveSession:
    """Owns the Simulation on its own thread; everything else talks to it through commands."""

    def __init__(self, cfg: LiveCfg, *, engine: Engine, models_dir: Path | None = None) -> None:
        self.cfg = cfg
        self.engine = engine
        self.models_dir = models_dir or get_settings().models_dir
        self._queue: queue.Queue[cmd.Command] = queue.Queue()
        self._stop = threading.Event()
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rdlnav-sim", daemon=True)
        self._init_error: BaseException | None = None
        self.keyboard = KeyboardController()
        self.state: dict[str, Any] = {}
        self.frame: CameraFrame | None = None
        self.poses: RobotPoses | None = None
        self.world: BuiltWorld | None = None
        self.world_version = 0
        self.alive = False
        self.tick_overruns = 0
        # Episodes whose closing write was refused (full or read-only disk): closed as
        # interrupted once the database takes writes again.
        self._unclosed: set[int] = set()

    # -- outside the thread --------------------------------------------------------------------

    def start(self) -> None:
        """Start the thread and wait until the first world is loaded (or fails to load)."""
        self._thread.start()
        if not self._ready.wait(self.cfg.ready_timeout_s):
            raise SessionError("the simulation did not start in time")
        if self._init_error is not None:
            raise self._init_error

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10)

    def submit(self, command: cmd.Command) -> cmd.Command:
        """Queue a command for the simulation thread; its `reply` future gives the result."""
        if not self.alive:
            command.reply.set_exception(SessionError("the simulation is not running"))
        else:
            self._queue.put(command)
        return command

    def call(self, command: cmd.Command, timeout: float = 30.0) -> Any:
        """Submit and wait for the result (for scripts and tests; routes await the future)."""
        return self.submit(command).reply.result(timeout)

    # -- the thread ------------------------------------------------------------------------------

    def _run(self) -> None:
        try:
            self.recorder = Recorder(self.engine)
            self.interventions = Recorder(self.engine)
            self._load(self.cfg.world)
        except BaseException as e:  # reported to start()
            self._init_error = e
            self._ready.set()
            return
        self.alive = True
        self._ready.set()
        try:
            self._loop()
        finally:
            self.alive = False
            self._drain_refusing()
            for rec in (self.recorder, self.interventions):
                if rec.recording:
                    rec.stop("interrupted")
            self.sim.close()

    def _loop(self) -> None:
        tick = self.cfg.tick_s
        next_t = time.monotonic()
        while not self._stop.is_set():
            self._drain()
            if self.replay is not None and not self.running:
                self._replay_tick(tick)
            elif self.running:
                try:
                    self._tick(tick)
                except Exception:  # a failing step must not end the loop
                    log.exception("simulation step failed; pausing")
                    self.running = False
                    self._error = "a simulation step failed; see the server log"
            self._publish()
            next_t += tick
            delay = next_t - time.monotonic()
            if delay > 0:
                self._stop.wait(delay)
            elif delay < -0.5:
                self.tick_overruns += 1
                next_t = time.monotonic()

    def _drain(self) -> None:
        while True:
            try:
                command = self._queue.get_nowait()
            except queue.Empty:
                return
            try:
                result = self._handle(command)
            except (SessionError, WorldFileError, ValueError) as e:
                command.reply.set_exception(e)
            except Exception as e:  # noqa: BLE001 (nothing a client sends may stop the loop)
                if (words := refused_write(e)) is not None:
                    refusal = StorageError(words)
                    self._error = str(refusal)
                    log.error("command %s: %s", type(command).__name__, refusal)
                    self._publish()  # a caller reading `state` after the reply sees the error
                    command.reply.set_exception(refusal)
                    continue
                log.exception("command %r failed", command)
                command.reply.set_exception(SessionError(f"internal error: {e}"))
            else:
                self._publish()  # so that a caller reading `state` after the reply sees it
                command.reply.set_result(result)

    def _drain_refusing(self) -> None:
        while True:
            try:
                self._queue.get_nowait().reply.set_exception(SessionError("the server stopped"))
            except queue.Empty:
                return

    # -- world and driver ----------------------------------------------------------------------

    def _load(self, world_name: str) -> None:
        world = load_world(world_name)
        old = getattr(self, "sim", None)
        if old is not None:
            old.close()
        self.world = world
        self.sim = Simulation(world, self.cfg.sim)
        self.world_version += 1
        self.start_index = 0
        self.running = False
        self.driver_name = "keyboard"
        self.controller: Controller = self.keyboard
        self.step_by_human = False
        self.replay: dict | None = None
        self._error: str | None = None
        self._place(0)

    def _place(self, start: int) -> None:
        self._end_intervention()
        self.start_index = start
        self.obs: Observation = self.sim.reset(start)
        self.controller.reset()
        self.in_step = False
        self.elapsed = 0.0
        self.steps = 0
        self.counts = FailureCounts()
        self.trail: deque[tuple[float, float, float]] = deque(maxlen=self.cfg.trail_max)
        self._last_trail_t = -math.inf
        self._rt_window: deque[tuple[float, float]] = deque()
        self._frame_due = 0.0
        self._show(self.obs.rgb, self.obs.depth, self.obs.features.guide_cells)

    def _make_controller(self, name: str) -> Controller:
        assert self.world is not None
        if name == "keyboard":
            return self.keyboard
        if name == "expert":
            return ExpertController(self.world)
        if name == "random":
            return RandomWalkController(seed=int(time.time()))
        if name.startswith("model:"):
            try:
                return load_controller(name.removeprefix("model:"), self.models_dir)
            except ModelError as e:
                raise SessionError(str(e)) from None
        raise SessionError(
            f"unknown driver {name!r}: choose one of {', '.join(DRIVERS)} or model:ID"
        )

    # -- commands --------------------------------------------------------------------------------

    def _handle(self, c: cmd.Command) -> Any:
        match c:
            case cmd.Key():
                return self._key(c)
            case cmd.Action(kind="start"):
                self.replay = None
                self.running = True
            case cmd.Action(kind="pause"):
                self.running = False
                self._end_intervention()
            case cmd.Action(kind="reset"):
                self._place(self.start_index)
            case cmd.Action(kind="next_start"):
                assert self.world is not None
                self._place((self.start_index + 1) % len(self.world.spec.starts))
            case cmd.SetDriver():
                self._end_intervention()
                self.controller = self._make_controller(c.driver)
                self.driver_name = c.driver
                self.controller.reset()
                self.running = True
            case cmd.StartRecording():
                return self._start_recording(c)
            case cmd.StopRecording():
                return self._stop_recording()
            case cmd.DiscardRecording():
                return self._discard()
            case cmd.SwitchWorld():
                if self.recorder.recording:
                    self.recorder.stop()
                self._end_intervention()
                self._load(c.world)
                return self.world.spec.name
            case cmd.Replay():
                return self._start_replay(c)
            case cmd.DeadMan():
                # The tab's keys are released whoever drives (a takeover ends and the model
                # resumes); only keyboard driving stops.
                self.keyboard.release_all()
                if self.driver_name == "keyboard":
                    self.running = False
            case _:
                raise SessionError(f"unknown command {c!r}")
        return None

    @property
    def model_driving(self) -> bool:
        return isinstance(self.controller, LearnedController)

    def _key(self, c: cmd.Key) -> None:
        """Steering keys: drive, or take over from a model while held (it resumes on release)."""
        if not c.down:
            self.keyboard.release(c.key)
            return
        self.keyboard.press(c.key)
        if not self.model_driving and self.driver_name != "keyboard":
            self.controller = self.keyboard
            self.driver_name = "keyboard"
        new = self.keyboard.command()
        if self.running and self.in_step and (new != self.sim.step_command or self.model_driving):
            self.sim.relabel(new)
            self.step_by_human = self.model_driving

    def _start_replay(self, c: cmd.Replay) -> int:
        if self.recorder.recording:
            raise SessionError("stop recording before replaying an episode")
        if len(c.qpos) < 2:
            raise SessionError(f"episode {c.episode_id} has fewer than two frames")
        assert self.world is not None
        if c.world != self.world.spec.name:
            self._load(c.world)
        self.running = False
        self._end_intervention()
        self.replay = {"episode": c.episode_id, "qpos": np.asarray(c.qpos), "t": 0.0}
        self.trail.clear()
        return c.episode_id

    def _replay_tick(self, dt: float) -> None:
        """Advance the replay: recorded poses at the control period, interpolated between."""
        r = self.replay
        assert r is not None
        r["t"] += dt
        pos = r["t"] / self.sim.control_period_s
        k = int(pos)
        q = r["qpos"]
        if k >= len(q) - 1:
            self.sim.show_state(q[-1])
            self.replay = None
            return
        frac = pos - k
        blend = q[k] * (1 - frac) + q[k + 1] * frac
        quat = blend[3:7]
        blend[3:7] = quat / np.linalg.norm(quat)
        self.sim.show_state(blend)

    def _end_intervention(self) -> None:
        if getattr(self, "interventions", None) is not None and self.interventions.recording:
            self.interventions.stop()

    def _start_recording(self, c: cmd.StartRecording) -> int:
        if self.recorder.recording:
            raise SessionError(f"already recording episode {self.recorder.episode_id}")
        assert self.world is not None
        self._error = None  # a new recording: an earlier recording's failure is history
        self._close_unclosed()
        return self.recorder.start(
            world=self.world.spec.name,
            driver=self.driver_name,
            control_period_s=self.sim.control_period_s,
            operator=c.operator,
            notes=c.notes,
            tags=c.tags,
        )

    def _close_unclosed(self) -> None:
        """Mark episodes whose closing write was refused as interrupted, where it now works."""
        if self._unclosed:
            with contextlib.suppress(Exception):  # still refused: try again next time
                mark_interrupted(self.engine, self._unclosed)
                self._unclosed.clear()

    def _stop_recording(self) -> dict[str, int]:
        if not self.recorder.recording:
            raise SessionError("not recording")
        ep_id = self.recorder.episode_id
        return {"episode_id": ep_id, "frames": self.recorder.stop()}

    def _discard(self) -> int:
        if not self.recorder.recording:
            raise SessionError("not recording: there is no current episode to discard")
        ep_id = self.recorder.episode_id
        self.recorder.stop()
        with Session(self.engine) as s:
            s.exec(delete(Frame).where(Frame.episode_id == ep_id))
            s.exec(delete(Episode).where(Episode.id == ep_id))
            s.commit()
        return ep_id

    # -- stepping --------------------------------------------------------------------------------

    def _begin(self) -> None:
        command = self.controller.act(self.obs)
        # A model keeps watching while a person holds a key, so its memory is current when it
        # resumes; the key's command is the one that drives.
        self.step_by_human = self.model_driving and bool(self.keyboard.held)
        if self.step_by_human:
            command = self.keyboard.command()
        self.sim.begin_step(command)
        self.in_step, self.elapsed = True, 0.0

    def _tick(self, dt: float) -> None:
        if not self.in_step:
            self._begin()
        self.sim.advance(dt)
        self.elapsed += dt
        if self.elapsed >= self.sim.control_period_s - 1e-9:
            self._boundary()
        self._frame_due -= dt
        if self._frame_due <= 0:
            rgb, depth, features = self.sim.render_view()
            self._show(rgb, depth, features.guide_cells)
        now = time.monotonic()
        self._rt_window.append((now, self.sim.data.time))
        while self._rt_window and now - self._rt_window[0][0] > 3.0:
            self._rt_window.popleft()

    def _boundary(self) -> None:
        done, command = self.obs, self.sim.step_command
        self._finish(done, command, human=self.step_by_human)
        self.obs = self.sim.end_step()
        if self.obs.failures.needs_reset:
            self._finish(self.obs, self.controller.act(self.obs))
            self.obs = self.sim.recover()
        self._begin()  # the next step starts now, so a command is always in effect
        self._show(self.obs.rgb, self.obs.depth, self.obs.features.guide_cells)

    def _finish(self, obs: Observation, command: float, *, human: bool = False) -> None:
        """A control step is over: count its failures and record it.

        Steps a person drove during a model's drive also go into an episode of their own,
        tagged `intervention`: each takeover becomes one episode (human-gated DAgger data).
        """
        self.steps += 1
        self.counts.add(obs.failures)
        if self.recorder.recording:
            try:
                self.recorder.add(obs, command)
            except RecorderError as e:
                self._recording_failed(self.recorder, e)
        if human:
            if not self.interventions.recording:
                assert self.world is not None
                self.interventions.start(
                    world=self.world.spec.name,
                    driver="keyboard",
                    control_period_s=self.sim.control_period_s,
                    tags=["intervention", self.driver_name],
                    notes=f"takeover while {self.driver_name} drove",
                )
            try:
                self.interventions.add(obs, command)
            except RecorderError as e:
                self._recording_failed(self.interventions, e)
        else:
            self._end_intervention()

    def _recording_failed(self, recorder: Recorder, error: RecorderError) -> None:
        """A write was refused (a full or read-only disk): stop that recording, keep driving.

        The frames committed before the failure stay, in an episode marked interrupted; the
        simulation goes on, and the page and the log say what happened, once.
        """
        ep_id = recorder.episode_id
        try:
            recorder.stop("interrupted")
        except Exception:  # noqa: BLE001 (closing the episode may be refused too)
            if ep_id is not None:
                self._unclosed.add(ep_id)
        words = refused_write(error)
        if words is not None:
            why = f"the database refused a write ({words})"
            hint = " Is the disk full or read-only?"
        else:
            why = f"the recorder failed ({driver_words(error.__cause__ or error)})"
            hint = " See the server log."
        self._error = (
            f"recording of episode {ep_id} stopped: {why}; the frames written before it are "
            f"kept and the episode is marked interrupted.{hint}"
        )
        log.error("%s", self._error)

    # -- publishing ------------------------------------------------------------------------------

    def _show(self, rgb: np.ndarray, depth: np.ndarray, cells: np.ndarray) -> None:
        self._frame_due = 1.0 / self.cfg.frame_hz
        version = (self.frame.version + 1) if self.frame else 1
        bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
        self.frame = CameraFrame(
            version=version,
            rgb_jpeg=jpeg(bgr),
            depth_jpeg=jpeg(depth_colormap(depth, self.cfg.sim.perception.depth_max_m)),
            guide_cells=cells.tolist(),
        )

    def _publish(self) -> None:
        d, m = self.sim.data, self.sim.model
        bodies = {}
        for name in _ROBOT_BODIES:
            bid = m.body(name).id
            bodies[name] = (
                tuple(float(v) for v in d.xpos[bid]),
                tuple(float(v) for v in d.xquat[bid]),
            )
        pos = bodies["robot"][0]
        if d.time - self._last_trail_t >= self.cfg.trail_every_s:
            self.trail.append(pos)
            self._last_trail_t = d.time
        version = (self.poses.version + 1) if self.poses else 1
        self.poses = RobotPoses(
            version=version,
            world_version=self.world_version,
            bodies=bodies,
            trail=tuple(self.trail),
        )
        self.state = self._state_dict()

    def _state_dict(self) -> dict[str, Any]:
        d, obs = self.sim.data, self.obs
        x, y, yaw, speed, yaw_rate = self.sim.kinematics()
        rt = None
        if len(self._rt_window) > 1:
            (w0, s0), (w1, s1) = self._rt_window[0], self._rt_window[-1]
            rt = round((s1 - s0) / (w1 - w0), 3) if w1 > w0 else None
        assert self.world is not None
        return {
            "world": self.world.spec.name,
            "world_version": self.world_version,
            "t": round(float(d.time), 3),
            "pose": {"x": x, "y": y, "yaw": yaw},
            "roll_deg": obs.pose.roll_deg,
            "pitch_deg": obs.pose.pitch_deg,
            "yaw_rate_dps": yaw_rate,
            "speed_mps": speed,
            "command": self.sim.step_command if (self.running and self.in_step) else 0.0,
            "driving": self.running,
            "driver": self.driver_name,
            "takeover": self.model_driving and bool(self.keyboard.held),
            "intervention": self.interventions.episode_id,
            "replaying": self.replay["episode"] if self.replay else None,
            "keys": self.keyboard.held,
            "recording": self.recorder.episode_id,
            "episode_frames": self.recorder.frames if self.recorder.recording else 0,
            "steps": self.steps,
            "control_period_s": self.sim.control_period_s,
            "start_index": self.start_index,
            "wall_distance_m": obs.wall_distance_m,
            "failures": self.counts.as_dict(),
            "flags": obs.failures.as_dict(),
            "real_time_factor": rt,
            "error": self._error,
        }
