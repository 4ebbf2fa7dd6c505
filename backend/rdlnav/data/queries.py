"""Reads (and the labeler's bulk writes) behind the web pages: the episode table in one GROUP
BY query, an episode's per-frame tracks, frame images and grids, recorded poses, and jobs."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel
from sqlalchemy import Subquery, case, func
from sqlmodel import Session, select

from rdlnav.data.labels import effective
from rdlnav.data.tables import Episode, Frame, Job, JobEvent, LabelEdit
from rdlnav.sim import FAILURE_KEYS

__all__ = [
    "SPLITS",
    "TRACK_COLUMNS",
    "BulkAction",
    "BulkError",
    "EpisodeNotFound",
    "EpisodeRow",
    "EpisodeSort",
    "bulk_update",
    "episode_edits",
    "episode_poses",
    "episode_qpos",
    "episode_table",
    "episode_tracks",
    "frame_grid",
    "frame_images",
    "job_events",
    "list_episodes",
    "list_jobs",
]

EpisodeSort = Literal["id", "-id", "frames", "-frames", "world", "started_at", "-started_at"]
BulkAction = Literal["tag", "untag", "split", "delete", "restore"]
SPLITS = ("train", "val", "test", "none")  # "none" clears the split
# The per-frame columns of an episode's tracks; "command" is returned as "recorded".
TRACK_COLUMNS = (
    "index",
    "t",
    "command",
    "applied",
    "x",
    "y",
    "yaw_deg",
    "roll_deg",
    "pitch_deg",
    "wall_distance_m",
    "route_s",
    "reset",
    *FAILURE_KEYS,
)
_POSE_COLUMNS = ("x", "y", "yaw_deg", "route_s", "wall_distance_m")


class EpisodeNotFound(LookupError):
    """An episode id with no row."""


class BulkError(ValueError):
    """A bulk action without the value it needs; the message names the field."""


class EpisodeRow(BaseModel):
    """One row of the labeler's episode table."""

    id: int
    world: str
    driver: str
    operator: str | None
    started_at: str
    duration_s: float  # simulated time: frames x control period
    control_period_s: float  # seconds per frame (one control step)
    frames: int
    status: str
    tags: list[str]
    split: str | None
    deleted: bool
    failures: dict[str, int]  # frames flagged, per failure key
    commands: dict[str, int]  # frames labelled with each command, keyed by the command


def list_episodes(*, session: Session, limit: int) -> list[Episode]:
    """The newest `limit` episodes that are not deleted, newest first."""
    return list(
        session.exec(
            select(Episode)
            .where(Episode.deleted_at.is_(None))  # type: ignore[union-attr]
            .order_by(Episode.id.desc())  # type: ignore[union-attr]
            .limit(limit)
        ).all()
    )


def _frame_counts(commands: Sequence[float]) -> Subquery:
    """Per episode: frames flagged with each failure, frames labelled with each command."""
    flags = [func.sum(case((getattr(Frame, k), 1), else_=0)).label(k) for k in FAILURE_KEYS]
    labels = [
        func.sum(case((Frame.command == c, 1), else_=0)).label(f"command_{i}")
        for i, c in enumerate(commands)
    ]
    return select(Frame.episode_id, *flags, *labels).group_by(Frame.episode_id).subquery()


def episode_table(
    *,
    session: Session,
    commands: Sequence[float],
    world: str | None = None,
    status: str | None = None,
    tag: str | None = None,
    split: str | None = None,
    deleted: bool = False,
    sort: EpisodeSort = "-id",
) -> list[EpisodeRow]:
    """Episodes (deleted ones, or the others) with failure counts and a command histogram,
    filtered and sorted; `commands` are the histogram's bins."""
    counts = _frame_counts(commands)
    names = [*FAILURE_KEYS, *(f"command_{i}" for i in range(len(commands)))]
    wanted = ((Episode.world, world), (Episode.status, status), (Episode.split, split))
    query = (
        select(Episode, *(func.coalesce(counts.c[n], 0) for n in names))
        .outerjoin(counts, counts.c.episode_id == Episode.id)
        .where(Episode.deleted_at.is_not(None) if deleted else Episode.deleted_at.is_(None))  # type: ignore[union-attr]
        .where(*(column == value for column, value in wanted if value))
        .order_by(Episode.id)
    )
    rows = [
        _row(ep, [int(n) for n in found], commands)
        for ep, *found in session.exec(query).all()
        if not tag or tag in (ep.tags or [])
    ]
    key, reverse = sort.lstrip("-"), sort.startswith("-")
    return sorted(rows, key=lambda r: (getattr(r, key) is None, getattr(r, key)), reverse=reverse)


def _row(ep: Episode, counts: list[int], commands: Sequence[float]) -> EpisodeRow:
    n = len(FAILURE_KEYS)
    return EpisodeRow(
        id=ep.id,
        world=ep.world,
        driver=ep.driver,
        operator=ep.operator,
        started_at=ep.started_at.isoformat(),
        duration_s=ep.frames * ep.control_period_s,
        control_period_s=ep.control_period_s,
        frames=ep.frames,
        status=ep.status,
        tags=ep.tags,
        split=ep.split,
        deleted=ep.deleted_at is not None,
        failures=dict(zip(FAILURE_KEYS, counts[:n], strict=True)),
        commands={str(int(c)): k for c, k in zip(commands, counts[n:], strict=True)},
    )


def bulk_update(
    *, session: Session, ids: Sequence[int], action: BulkAction, value: str | None = None
) -> list[int]:
    """Tag, untag, set the split of, soft-delete or restore episodes; all or none are changed
    (EpisodeNotFound names the first missing id). Returns the ids changed."""
    if action in ("tag", "untag", "split") and not value:
        raise BulkError(f"value: {action} needs a value")
    if action == "split" and value not in SPLITS:
        raise BulkError(f"value: split must be {', '.join(SPLITS[:-1])} or {SPLITS[-1]}")
    for episode_id in ids:
        ep = session.get(Episode, episode_id)
        if ep is None:
            session.rollback()
            raise EpisodeNotFound(f"no episode {episode_id}")
        if action == "tag" and value not in ep.tags:
            ep.tags = [*ep.tags, value]
        elif action == "untag":
            ep.tags = [t for t in ep.tags if t != value]
        elif action == "split":
            ep.split = None if value == "none" else value
        elif action == "delete":
            ep.deleted_at = ep.deleted_at or datetime.now(UTC)
        elif action == "restore":
            ep.deleted_at = None
        session.add(ep)
    session.commit()
    return list(ids)


def episode_tracks(*, session: Session, episode_id: int) -> dict[str, list[Any]]:
    """Every per-frame track of an episode in frame order, with the effective labels
    ("command", "included") and the segment tags."""
    rows = session.exec(
        select(*(getattr(Frame, c) for c in TRACK_COLUMNS))
        .where(Frame.episode_id == episode_id)
        .order_by(Frame.index)
    ).all()
    out: dict[str, list[Any]] = {
        ("recorded" if c == "command" else c): [r[i] for r in rows]
        for i, c in enumerate(TRACK_COLUMNS)
    }
    labels = effective(session, episode_id)
    out["command"] = labels.command.tolist()
    out["included"] = labels.included.tolist()
    out["segment_tags"] = labels.tags
    return out


def episode_poses(*, session: Session, episode_id: int) -> list[dict[str, float]]:
    """Each frame's x, y, yaw_deg, route_s and wall_distance_m, in frame order."""
    rows = session.exec(
        select(*(getattr(Frame, c) for c in _POSE_COLUMNS))
        .where(Frame.episode_id == episode_id)
        .order_by(Frame.index)
    ).all()
    return [dict(zip(_POSE_COLUMNS, r, strict=True)) for r in rows]


def episode_qpos(*, session: Session, episode_id: int) -> list[np.ndarray]:
    """Each frame's joint positions (float64), in frame order."""
    rows = session.exec(
        select(Frame.qpos).where(Frame.episode_id == episode_id).order_by(Frame.index)
    ).all()
    return [np.frombuffer(q, "<f8").copy() for q in rows]


def frame_images(*, session: Session, episode_id: int, index: int) -> tuple[bytes, bytes] | None:
    """A frame's encoded colour image and 16-bit depth PNG, or None without that frame."""
    row = session.exec(
        select(Frame.color, Frame.depth_png).where(
            Frame.episode_id == episode_id, Frame.index == index
        )
    ).first()
    return None if row is None else (row[0], row[1])


def frame_grid(
    *, session: Session, episode_id: int, index: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """A frame's depth grid (float32) and its 6x8 guideline cells (bool), or None."""
    row = session.exec(
        select(Frame.grid, Frame.guide_cells).where(
            Frame.episode_id == episode_id, Frame.index == index
        )
    ).first()
    if row is None:
        return None
    grid = np.frombuffer(row[0], "<f4").astype(np.float32)
    return grid, np.frombuffer(row[1], np.uint8).astype(bool).reshape(6, 8)


def episode_edits(*, session: Session, episode_id: int) -> list[LabelEdit]:
    """Every label edit of an episode, undone and dropped ones too, oldest first."""
    return list(
        session.exec(
            select(LabelEdit).where(LabelEdit.episode_id == episode_id).order_by(LabelEdit.id)
        ).all()
    )


def list_jobs(*, session: Session, limit: int) -> list[Job]:
    """The newest `limit` jobs, newest first."""
    return list(session.exec(select(Job).order_by(Job.id.desc()).limit(limit)).all())  # type: ignore[union-attr]


def job_events(*, session: Session, job_id: int, after: int = 0) -> list[JobEvent]:
    """A job's progress and log events with ids above `after`, oldest first."""
    return list(
        session.exec(
            select(JobEvent)
            .where(JobEvent.job_id == job_id, JobEvent.id > after)
            .order_by(JobEvent.id)
        ).all()  # type: ignore[arg-type]
    )
