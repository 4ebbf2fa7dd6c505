"""The recorder: one writer thread turns observations into committed SQLite rows.

The simulation thread only enqueues (observation, command) pairs; image encoding and inserts
happen on the writer thread, which commits at least every `commit_interval_s`. A process killed
mid-episode therefore keeps every frame committed so far, with contiguous indices, and the
episode is marked interrupted by the next process that opens the database.
"""

from __future__ import annotations

import os
import queue
import socket
import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Literal

import cv2
import numpy as np
from sqlalchemy import Engine, delete, insert, update
from sqlmodel import Session

from rdlnav.data.tables import Episode, Frame
from rdlnav.sim import Observation

__all__ = ["Recorder", "RecorderCfg", "RecorderError", "delete_episode", "encode_frame"]

_STOP = object()


class RecorderError(RuntimeError):
    """The recorder was used out of order, or its writer failed."""


@dataclass(frozen=True, kw_only=True)
class RecorderCfg:
    """Image encoding and commit cadence."""

    color_format: Literal["jpeg", "png"] = "jpeg"
    jpeg_quality: int = 90
    commit_interval_s: float = 0.5
    queue_size: int = 512


def _f32(a: np.ndarray) -> bytes:
    return np.asarray(a, dtype="<f4").tobytes()


def encode_frame(
    episode_id: int,
    index: int,
    obs: Observation,
    command: float,
    cfg: RecorderCfg,
    applied: float | None = None,
) -> dict:
    """One frame row as a dict of column values (images encoded)."""
    depth_mm = np.clip(np.rint(np.nan_to_num(obs.depth, nan=0.0) * 1000.0), 0, 65535).astype(
        np.uint16
    )
    ok_d, depth_png = cv2.imencode(".png", depth_mm)
    bgr = cv2.cvtColor(obs.rgb, cv2.COLOR_RGB2BGR)
    if cfg.color_format == "jpeg":
        ok_c, color = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, cfg.jpeg_quality])
    else:
        ok_c, color = cv2.imencode(".png", bgr)
    if not (ok_d and ok_c):
        raise RecorderError("image encoding failed")
    p, f = obs.pose, obs.failures
    return {
        "episode_id": episode_id,
        "index": index,
        "t": obs.t,
        "command": float(command),
        "applied": None if applied is None or applied == command else float(applied),
        "x": p.x,
        "y": p.y,
        "z": p.z,
        "yaw_deg": p.yaw_deg,
        "roll_deg": p.roll_deg,
        "pitch_deg": p.pitch_deg,
        "speed_mps": obs.speed_mps,
        "wall_distance_m": obs.wall_distance_m,
        "route_s": obs.route_s,
        "reset": obs.reset,
        **f.as_dict(),
        "qpos": np.asarray(obs.qpos, "<f8").tobytes(),
        "qvel": np.asarray(obs.qvel, "<f8").tobytes(),
        "imu": _f32(np.concatenate([obs.imu.gyro, obs.imu.acc, obs.imu.quat])),
        "grid": _f32(obs.features.depth_grid),
        "expert": _f32(obs.features.expert),
        "guide_cells": obs.features.guide_cells.astype(np.uint8).tobytes(),
        "depth_png": depth_png.tobytes(),
        "color": color.tobytes(),
    }


class Recorder:
    """Records one episode at a time into the database behind `engine`."""

    def __init__(self, engine: Engine, cfg: RecorderCfg | None = None) -> None:
        self.engine = engine
        self.cfg = cfg or RecorderCfg()
        self.episode_id: int | None = None
        self._index = 0
        self._queue: queue.Queue = queue.Queue(maxsize=self.cfg.queue_size)
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None

    @property
    def recording(self) -> bool:
        return self.episode_id is not None

    @property
    def frames(self) -> int:
        """Frames handed to the recorder in the current episode."""
        return self._index

    def start(
        self,
        *,
        world: str,
        driver: str,
        control_period_s: float,
        operator: str | None = None,
        notes: str = "",
        tags: list[str] | None = None,
    ) -> int:
        """Open a new episode; returns its id."""
        if self.recording:
            raise RecorderError(f"episode {self.episode_id} is still recording; stop it first")
        ep = Episode(
            world=world,
            driver=driver,
            operator=operator,
            notes=notes,
            tags=list(tags or []),
            control_period_s=control_period_s,
            color_format=self.cfg.color_format,
            writer_pid=os.getpid(),
            writer_host=socket.gethostname(),
        )
        with Session(self.engine) as session:
            session.add(ep)
            session.commit()
            session.refresh(ep)
        self.episode_id, self._index, self._error = ep.id, 0, None
        self._thread = threading.Thread(
            target=self._write, args=(ep.id,), daemon=True, name=f"recorder-{ep.id}"
        )
        self._thread.start()
        return ep.id

    def add(self, obs: Observation, command: float, applied: float | None = None) -> None:
        """Queue one frame: the observation and the command chosen for it (its label).

        `applied` is the command actually executed, if it differs from the label.
        """
        if self.episode_id is None:
            raise RecorderError("no episode is recording")
        if self._error is not None:
            raise RecorderError(f"the recorder's writer failed: {self._error}") from self._error
        self._queue.put((self._index, obs, command, applied))
        self._index += 1

    def stop(self, status: Literal["complete", "interrupted"] = "complete") -> int:
        """Flush, close the episode with `status`, and return its committed frame count."""
        if self.episode_id is None:
            raise RecorderError("no episode is recording")
        self._queue.put(_STOP)
        assert self._thread is not None
        self._thread.join()
        ep_id, self.episode_id = self.episode_id, None
        with Session(self.engine) as session:
            ep = session.get(Episode, ep_id)
            assert ep is not None
            ep.status = status if self._error is None else "interrupted"
            ep.ended_at = datetime.now(UTC)
            session.add(ep)
            session.commit()
            frames = ep.frames
        if self._error is not None:
            raise RecorderError(f"the recorder's writer failed: {self._error}") from self._error
        return frames

    def _write(self, episode_id: int) -> None:
        rows: list[dict] = []
        last_commit = time.monotonic()
        try:
            while True:
                timeout = max(0.0, self.cfg.commit_interval_s - (time.monotonic() - last_commit))
                try:
                    item = self._queue.get(timeout=timeout)
                except queue.Empty:
                    item = None
                if item is _STOP:
                    if rows:
                        self._commit(episode_id, rows)
                    return
                if item is not None:
                    index, obs, command, applied = item
                    rows.append(encode_frame(episode_id, index, obs, command, self.cfg, applied))
                if time.monotonic() - last_commit >= self.cfg.commit_interval_s:
                    if rows:
                        self._commit(episode_id, rows)
                        rows = []
                    last_commit = time.monotonic()
        except BaseException as e:  # surfaced to the caller by add() and stop()
            self._error = e
            while self._queue.get() is not _STOP:
                pass

    def _commit(self, episode_id: int, rows: list[dict]) -> None:
        with self.engine.begin() as conn:
            conn.execute(insert(Frame), rows)
            conn.execute(
                update(Episode)
                .where(Episode.id == episode_id)
                .values(frames=Episode.frames + len(rows))
            )


def delete_episode(*, engine: Engine, episode_id: int) -> None:
    """Delete an episode and its frames for good (a recording thrown away, not soft-deleted)."""
    with Session(engine) as session:
        session.exec(delete(Frame).where(Frame.episode_id == episode_id))
        session.exec(delete(Episode).where(Episode.id == episode_id))
        session.commit()
