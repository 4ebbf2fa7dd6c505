"""The live session's recordings: the episode a person asks for, and takeover episodes.

Steps a person drove during a model's drive also go into an episode of their own, tagged
`intervention`: each takeover becomes one episode (human-gated DAgger data).
"""

from __future__ import annotations

import contextlib
import logging
from typing import Literal

from sqlalchemy import Engine

from rdlnav.data import (
    Recorder,
    RecorderError,
    delete_episode,
    driver_words,
    mark_interrupted,
    refused_write,
)
from rdlnav.live.commands import StartRecording
from rdlnav.live.errors import SessionError
from rdlnav.live.world_state import WorldState
from rdlnav.sim import Observation

__all__ = ["Recordings"]

log = logging.getLogger(__name__)
_Closing = Literal["complete", "interrupted", "discarded"]  # how a recording ends, for the log


class Recordings:
    """Two recorders: `episode` (started and stopped on request) and `takeover`."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.episode = Recorder(engine)
        self.takeover = Recorder(engine)
        # Episodes whose closing write was refused (full or read-only disk): closed as
        # interrupted once the database takes writes again.
        self._unclosed: set[int] = set()
        self._drivers: dict[int, str] = {}  # who drives each open episode, for the log

    def start(self, w: WorldState, c: StartRecording) -> int:
        """Open a new episode for whatever drives the loaded world; returns its id."""
        if self.episode.recording:
            raise SessionError(f"already recording episode {self.episode.episode_id}")
        self._close_unclosed()
        ep_id = self.episode.start(
            world=w.world.spec.name,
            driver=w.driver_name,
            control_period_s=w.sim.control_period_s,
            operator=c.operator,
            notes=c.notes,
            tags=c.tags,
        )
        self._started(ep_id, w.driver_name, w.world.spec.name)
        return ep_id

    def stop(self) -> dict[str, int]:
        """Close the episode being recorded (complete): its id and committed frame count."""
        if not self.episode.recording:
            raise SessionError("not recording")
        ep_id = self.episode.episode_id
        assert ep_id is not None
        return {"episode_id": ep_id, "frames": self._close(self.episode)}

    def discard(self) -> int:
        """Stop recording and delete the episode; returns its id."""
        if not self.episode.recording:
            raise SessionError("not recording: there is no current episode to discard")
        ep_id = self.episode.episode_id
        assert ep_id is not None
        self._close(self.episode, "discarded")
        delete_episode(engine=self.engine, episode_id=ep_id)
        return ep_id

    def end_takeover(self) -> None:
        """Close the takeover episode, if one is open (the model drives again)."""
        if self.takeover.recording:
            self._close(self.takeover)

    def close(self, status: Literal["complete", "interrupted"] = "complete") -> None:
        """Close whatever is recording: the episode first, then a takeover."""
        for rec in (self.episode, self.takeover):
            if rec.recording:
                self._close(rec, status)

    def _started(self, ep_id: int, driver: str, world: str) -> None:
        self._drivers[ep_id] = driver
        log.info("recording episode %d started: driver %s, world %s", ep_id, driver, world)

    def _close(self, recorder: Recorder, status: _Closing = "complete") -> int:
        """Stop a recorder (the episode closed as `status`) and log it; its frame count."""
        ep_id = recorder.episode_id
        assert ep_id is not None
        driver = self._drivers.pop(ep_id, "?")
        frames = recorder.stop("complete" if status == "discarded" else status)
        log.info(
            "recording episode %d stopped (%s): %d frame%s, driver %s",
            ep_id,
            status,
            frames,
            "" if frames == 1 else "s",
            driver,
        )
        return frames

    def add(self, w: WorldState, obs: Observation, command: float, *, human: bool) -> str | None:
        """Record a finished control step; one a person drove also goes into a takeover episode.

        Returns what the page should show if a write failed (that recording stops), else None.
        """
        error = None
        if self.episode.recording:
            try:
                self.episode.add(obs, command)
            except RecorderError as e:
                error = self._failed(self.episode, e)
        if not human:
            self.end_takeover()
            return error
        if not self.takeover.recording:
            ep_id = self.takeover.start(
                world=w.world.spec.name,
                driver="keyboard",
                control_period_s=w.sim.control_period_s,
                tags=["intervention", w.driver_name],
                notes=f"takeover while {w.driver_name} drove",
            )
            self._started(ep_id, f"keyboard (taking over from {w.driver_name})", w.world.spec.name)
        try:
            self.takeover.add(obs, command)
        except RecorderError as e:
            error = self._failed(self.takeover, e)
        return error

    def _close_unclosed(self) -> None:
        """Mark episodes whose closing write was refused as interrupted, where it now works."""
        if self._unclosed:
            with contextlib.suppress(Exception):  # still refused: try again next time
                mark_interrupted(self.engine, self._unclosed)
                self._unclosed.clear()

    def _failed(self, recorder: Recorder, error: RecorderError) -> str:
        """A write was refused (a full or read-only disk): stop that recording; say why.

        The frames committed before the failure stay, in an episode marked interrupted; the
        simulation goes on, and the page and the log say what happened, once.
        """
        ep_id = recorder.episode_id
        try:
            self._close(recorder, "interrupted")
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
        message = (
            f"recording of episode {ep_id} stopped: {why}; the frames written before it are "
            f"kept and the episode is marked interrupted.{hint}"
        )
        log.error("%s", message)
        return message

