"""The frames an export writes: each episode's kept frames with their effective commands.

Both formats read episodes through `read_episodes`, one episode at a time, so an export holds a
single episode's frames in memory. A frame is kept when its effective label includes it
(`data.labels.effective`); its action is the effective command, in degrees.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np
from sqlalchemy import Engine
from sqlmodel import Session, select

from rdlnav.data.labels import effective
from rdlnav.data.tables import Episode, Frame
from rdlnav.perception import FEATURE_NAMES

__all__ = [
    "EXPERT_NAMES",
    "GRID_NAMES",
    "STATE_NAMES",
    "ExportEpisode",
    "ExportError",
    "check_episodes",
    "depth_mm",
    "fps_of",
    "read_episodes",
    "rgb",
    "state",
    "vector",
]

STATE_NAMES = ("x", "y", "yaw_deg", "roll_deg", "pitch_deg")
GRID_NAMES = FEATURE_NAMES[:-4]
EXPERT_NAMES = FEATURE_NAMES[-4:]


class ExportError(ValueError):
    """The export cannot be made as asked; the message names the episode or folder."""


@dataclass(frozen=True, kw_only=True)
class ExportEpisode:
    """One episode as exported: its kept frames in order and their effective commands."""

    episode: Episode
    frames: list[Frame]
    actions: np.ndarray  # (T,) float32, degrees


def check_episodes(engine: Engine, ids: list[int]) -> list[Episode]:
    """The episodes of `ids`, in order; every id is checked before anything is written."""
    with Session(engine) as session:
        episodes = [session.get(Episode, i) for i in ids]
    missing = [i for i, ep in zip(ids, episodes, strict=True) if ep is None]
    if missing:
        raise ExportError(f"no episode {', '.join(map(str, missing))}")
    if not episodes:
        raise ExportError("no episodes to export: the selection is empty")
    return [ep for ep in episodes if ep is not None]


def fps_of(episodes: list[Episode]) -> float:
    """The frame rate the episodes share (1 / control period); mixed periods are refused."""
    periods = {ep.control_period_s for ep in episodes}
    if len(periods) > 1:
        detail = ", ".join(f"episode {ep.id}: {ep.control_period_s} s" for ep in episodes)
        raise ExportError(f"episodes have different control periods ({detail}); export apart")
    return 1.0 / periods.pop()


def _kept(session: Session, ep: Episode) -> ExportEpisode:
    labels = effective(session, ep.id)
    keep = {
        int(i): float(c)
        for i, c, inc in zip(labels.index, labels.command, labels.included, strict=True)
        if inc
    }
    rows = session.exec(select(Frame).where(Frame.episode_id == ep.id).order_by(Frame.index))
    frames = [f for f in rows.all() if f.index in keep]
    actions = np.array([keep[f.index] for f in frames], np.float32)
    return ExportEpisode(episode=ep, frames=frames, actions=actions)


def read_episodes(engine: Engine, episodes: list[Episode]) -> Iterator[ExportEpisode]:
    """Each episode with at least one kept frame, read when the caller reaches it."""
    for ep in episodes:
        with Session(engine) as session:
            exported = _kept(session, ep)
        if exported.frames:
            yield exported


def state(f: Frame) -> list[float]:
    """The pose: x, y (metres), yaw, roll, pitch (degrees)."""
    return [f.x, f.y, f.yaw_deg, f.roll_deg, f.pitch_deg]


def vector(blob: bytes) -> np.ndarray:
    """A little-endian float32 array stored as bytes."""
    return np.frombuffer(blob, "<f4")


def rgb(f: Frame) -> np.ndarray:
    """The colour image, (H, W, 3) uint8 RGB."""
    bgr = cv2.imdecode(np.frombuffer(f.color, np.uint8), cv2.IMREAD_COLOR)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def depth_mm(f: Frame) -> np.ndarray:
    """The depth image, (H, W) uint16 millimetres (0 = no return)."""
    return cv2.imdecode(np.frombuffer(f.depth_png, np.uint8), cv2.IMREAD_UNCHANGED)
