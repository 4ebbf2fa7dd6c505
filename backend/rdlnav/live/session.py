"""The live session: the one thread that owns the simulation while the web app runs.

Web handlers, websocket messages and viser callbacks call `submit()` with a typed command; the
thread handles each as it comes, ticks (20 ms of simulated time, paced to the wall clock), runs
the physics, and at each control-period boundary observes, asks the driver for a command and hands
the finished step to the recorder. Everything it shows the outside world is published as
immutable snapshots (`state`, `frame`, `poses`) that readers take without locks.

How a control step runs, and when a key takes effect, is in `rdlnav.live.stepping`.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import InvalidStateError
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy import Engine

from rdlnav.data import StorageError, refused_write
from rdlnav.learning import ModelError
from rdlnav.learning.drivers import DriverError, make_controller
from rdlnav.live import commands as cmd
from rdlnav.live import stepping
from rdlnav.live.errors import SessionError
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.listeners import Listeners
from rdlnav.live.publish import camera_frame, robot_poses, state_snapshot
from rdlnav.live.recording import Recordings
from rdlnav.live.replay import Playback
from rdlnav.live.snapshots import CameraFrame, RobotPoses
from rdlnav.live.world_state import Run, WorldState
from rdlnav.settings import get_settings
from rdlnav.sim import Observation, SimCfg, Simulation
from rdlnav.world import BuiltWorld, WorldFileError, is_world_path, load_world

__all__ = ["LiveCfg", "LiveSession", "SessionError"]

log = logging.getLogger(__name__)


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
        self._wake = threading.Event()  # a command came, or the thread is asked to stop
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rdlnav-sim", daemon=True)
        self._init_error: BaseException | None = None
        self.keyboard = KeyboardController()
        self.recordings = Recordings(engine)
        self._w: WorldState | None = None  # the loaded world; set by the thread's first load
        self._error: str | None = None  # what the page shows as having gone wrong last
        self.state: dict[str, Any] = {}
        self.frame: CameraFrame | None = None
        self.poses: RobotPoses | None = None
        self.world_version = 0
        self.alive = False
        self.tick_overruns = 0
        self._listeners = Listeners()
        # The worlds this session loaded from a file path (the served world file, say), by
        # name: so that such a world, and its episodes, load again by name after a switch.
        self._world_refs: dict[str, str] = {}

    @property
    def world(self) -> BuiltWorld | None:
        """The world being simulated (None until the thread has loaded one)."""
        w = self._w
        return w.world if w is not None else None

    def loaded_from(self, name: str) -> str | None:
        """The file this session loaded the world named `name` from, given a path to it; None
        for a world of worlds/ or gen:N loaded by name, and for a name it never loaded."""
        return self._world_refs.get(name)

    @property
    def sim(self) -> Simulation:
        """The simulation of the loaded world (its model is what the 3D view shows)."""
        return self._live.sim

    @property
    def _live(self) -> WorldState:
        assert self._w is not None, "no world is loaded yet"
        return self._w

    # -- outside the thread --------------------------------------------------------------------

    def start(self) -> None:
        """Start the thread and wait until the first world is loaded (or fails to load)."""
        self._thread.start()
        if not self._ready.wait(self.cfg.ready_timeout_s):
            raise SessionError("the simulation did not start in time")
        if self._init_error is not None:
            raise self._init_error

    def stop(self) -> None:
        """Stop the thread; recordings still open are closed as interrupted."""
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=10)

    def submit(self, command: cmd.Command) -> cmd.Command:
        """Queue a command for the simulation thread; its `reply` future gives the result."""
        if not self.alive:
            command.reply.set_exception(SessionError("the simulation is not running"))
        else:
            self._queue.put(command)
            self._wake.set()
        return command

    def on_publish(self, listener: Callable[[], None]) -> Callable[[], None]:
        """Call `listener` on the simulation thread after each publish; returns its remover.

        It must return at once (hand the news to another thread); an exception it raises is
        logged and does not stop the simulation.
        """
        return self._listeners.add(listener)

    def call(self, command: cmd.Command, timeout: float = 30.0) -> Any:
        """Submit and wait for the result (for scripts and tests; routes await the future)."""
        return self.submit(command).reply.result(timeout)

    # -- the thread ------------------------------------------------------------------------------

    def _run(self) -> None:
        try:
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
            self.recordings.close("interrupted")
            self._live.sim.close()

    def _loop(self) -> None:
        """Tick on the wall clock's schedule; a command wakes the loop and is handled at once.

        The tick after a command runs at once too, up to one tick ahead of its time (never
        more), so a key moves the robot without waiting out the rest of the tick.
        """
        tick = self.cfg.tick_s
        due = time.monotonic()  # when the next tick is due
        while not self._stop.is_set():
            self._wake.clear()
            self._drain()
            if time.monotonic() >= due - tick:
                self._tick_once(tick)
                due += tick
            self._publish()
            delay = due - time.monotonic()
            if delay > 0:
                self._wake.wait(delay)
            elif delay < -0.5:
                self.tick_overruns += 1
                due = time.monotonic()

    def _tick_once(self, tick: float) -> None:
        """One tick of simulated time: a replay's, or the driven robot's."""
        w = self._live
        if w.replay is not None:
            if stepping.replay_tick(w, tick, show=self._show):
                self._end_replay()
        elif w.running:
            try:
                stepping.tick(w, tick, self.keyboard, finish=self._record, show=self._show)
            except Exception:  # a failing step must not end the loop
                log.exception("simulation step failed; pausing")
                w.running = False
                self._error = "a simulation step failed; see the server log"

    def _drain(self) -> None:
        while True:
            try:
                command = self._queue.get_nowait()
            except queue.Empty:
                return
            try:
                result = self._handle(command)
            except (SessionError, WorldFileError, ValueError) as e:
                _reply(command, error=e)
            except Exception as e:  # noqa: BLE001 (nothing a client sends may stop the loop)
                _reply(command, error=self._failure(command, e))
            else:
                self._publish()  # so that a caller reading `state` after the reply sees it
                _reply(command, result=result)

    def _failure(self, command: cmd.Command, e: Exception) -> Exception:
        """The reply to a command that failed unexpectedly: a refused write or an internal error."""
        if (words := refused_write(e)) is not None:
            refusal = StorageError(words)
            self._error = str(refusal)
            log.error("command %s: %s", type(command).__name__, refusal)
            self._publish()  # a caller reading `state` after the reply sees the error
            return refusal
        log.exception("command %r failed", command)
        return SessionError(f"internal error: {e}")

    def _drain_refusing(self) -> None:
        while True:
            try:
                _reply(self._queue.get_nowait(), error=SessionError("the server stopped"))
            except queue.Empty:
                return

    # -- world and driver ----------------------------------------------------------------------

    def _load(self, world_name: str) -> None:
        """Load a world: a new simulation, keyboard driving, paused, at start pose 0. A world
        of worlds/ or gen:N loads by its name; another name, from the file this session loaded
        a world of that name from."""
        try:
            world = load_world(world_name)
        except WorldFileError:
            if (path := self._world_refs.get(world_name)) is None:
                raise
            world = load_world(path)
        if is_world_path(world_name) and world.path is not None:
            self._world_refs[world.spec.name] = str(world.path)
        if self._w is not None:
            self._w.sim.close()
        sim = Simulation(world, self.cfg.sim)
        self.world_version += 1
        self._error = None
        run = self._new_run(sim, 0)
        self._w = WorldState(world=world, sim=sim, controller=self.keyboard, run=run)
        self.keyboard.reset()

    def _place(self, start: int) -> None:
        """Put the robot at a start pose: a new run, with the driver's memory cleared (a replay
        being shown ends)."""
        w = self._live
        w.replay = None
        w.run = self._new_run(w.sim, start)
        w.controller.reset()

    def _end_replay(self) -> None:
        """Stop showing a replay; the live robot is back at its start pose, paused."""
        w = self._live
        if w.replay is not None:
            log.info("replay of episode %d ended", w.replay.episode_id)
            self._place(w.run.start_index)

    def _new_run(self, sim: Simulation, start: int) -> Run:
        """A run from start pose `start` (the simulation is reset there; a takeover ends)."""
        self.recordings.end_takeover()
        obs = sim.reset(start)
        run = Run(start_index=start, obs=obs, trail=deque(maxlen=self.cfg.trail_max))
        self._show(run, obs.rgb, obs.depth, obs.features.guide_cells)
        return run

    def _set_driver(self, w: WorldState, name: str) -> None:
        """Let the named driver drive from now on (its memory cleared) and start driving."""
        self.recordings.end_takeover()
        try:
            w.controller = make_controller(
                name,
                w.world,
                models_dir=self.models_dir,
                seed=int(time.time()),
                keyboard=self.keyboard,
                model_paths=False,  # a driver comes from the web app: a model of models_dir
            )
        except (DriverError, ModelError) as e:
            raise SessionError(str(e)) from None
        w.driver_name = name
        self._end_replay()
        w.controller.reset()
        w.running = True

    def _switch_world(self, name: str) -> str:
        """Close the recording and load another world; its name."""
        self.recordings.close()
        self._load(name)
        return self._live.world.spec.name

    # -- commands --------------------------------------------------------------------------------

    def _handle(self, c: cmd.Command) -> Any:
        w = self._live
        match c:
            case cmd.Key() if c.down:
                stepping.press_key(w, self.keyboard, c.key)
            case cmd.Key():
                self.keyboard.release(c.key)
            case cmd.Action(kind="start"):
                self._end_replay()
                w.running = True
            case cmd.Action(kind="pause"):  # also ends a replay
                self._end_replay()
                w.running = False
                self.recordings.end_takeover()
            case cmd.Action(kind="reset"):
                self._place(w.run.start_index)
            case cmd.Action(kind="next_start"):
                self._place((w.run.start_index + 1) % len(w.world.spec.starts))
            case cmd.SetDriver():
                if c.world is not None and not w.is_world(c.world):
                    self._switch_world(c.world)
                self._set_driver(self._live, c.driver)
            case cmd.StartRecording():
                episode_id = self.recordings.start(w, c)
                self._error = None  # a new recording: an earlier one's failure is history
                return episode_id
            case cmd.StopRecording():
                return self.recordings.stop()
            case cmd.DiscardRecording():
                return self.recordings.discard()
            case cmd.SwitchWorld():
                return self._switch_world(c.world)
            case cmd.Replay():
                return self._start_replay(c)
            case cmd.DeadMan():
                # The tab's keys are released whoever drives (a takeover ends and the model
                # resumes); only keyboard driving stops.
                self.keyboard.release_all()
                if w.driver_name == "keyboard":
                    w.running = False
            case _:
                raise SessionError(f"unknown command {c!r}")
        return None

    def _start_replay(self, c: cmd.Replay) -> int:
        if self.recordings.episode.recording:
            raise SessionError("stop recording before replaying an episode")
        playback = Playback.of(c)
        if c.world != self._live.world.spec.name:
            self._load(c.world)
        w = self._live
        w.running = False
        self.recordings.end_takeover()
        w.replay = playback
        w.run.trail.clear()
        w.run.frame_due = 0.0  # the cameras show the replayed robot's view from its first tick
        return c.episode_id

    # -- stepping --------------------------------------------------------------------------------

    def _record(self, obs: Observation, command: float, human: bool) -> None:
        """Hand a finished step to the recordings; a step a person drove is a takeover's."""
        if (error := self.recordings.add(self._live, obs, command, human=human)) is not None:
            self._error = error

    # -- publishing ------------------------------------------------------------------------------

    def _show(self, run: Run, rgb: np.ndarray, depth: np.ndarray, cells: np.ndarray) -> None:
        run.frame_due = 1.0 / self.cfg.frame_hz
        self.frame = camera_frame(
            rgb, depth, cells, previous=self.frame, depth_max_m=self.cfg.sim.perception.depth_max_m
        )

    def _publish(self) -> None:
        w = self._live
        self.poses = robot_poses(
            w.sim,
            w.run,
            previous=self.poses,
            world_version=self.world_version,
            trail_every_s=self.cfg.trail_every_s,
        )
        self.state = state_snapshot(
            w,
            world_version=self.world_version,
            keyboard=self.keyboard,
            recordings=self.recordings,
            error=self._error,
        )
        self._listeners.call_all()


def _reply(command: cmd.Command, *, result: Any = None, error: BaseException | None = None) -> None:
    """Answer a command, unless its caller stopped waiting (a tab closed mid-command)."""
    with contextlib.suppress(InvalidStateError):  # the reply future was cancelled
        if error is not None:
            command.reply.set_exception(error)
        else:
            command.reply.set_result(result)
