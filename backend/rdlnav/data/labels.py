"""Effective labels: the recorded commands with the labeler's edits applied, undo and redo."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Literal

import numpy as np
from sqlmodel import Session, select

from rdlnav.data.tables import Frame, LabelEdit

__all__ = [
    "EDIT_KINDS",
    "EditError",
    "Labels",
    "add_edit",
    "active_edits",
    "effective",
    "redo",
    "undo",
]

EDIT_KINDS = ("command", "exclude", "include", "trim", "tag")
EditKind = Literal["command", "exclude", "include", "trim", "tag"]


class EditError(ValueError):
    """An edit that cannot apply; the message names the field."""


@dataclass(frozen=True, kw_only=True)
class Labels:
    """An episode's labels as training sees them."""

    index: np.ndarray  # (T,) frame indices
    recorded: np.ndarray  # (T,) commands as recorded
    command: np.ndarray  # (T,) effective commands
    included: np.ndarray  # (T,) bool: used for training
    tags: list[dict]  # segment tags: {"start", "end", "tag", "edit"}


def active_edits(session: Session, episode_id: int) -> list[LabelEdit]:
    """The edits in force, oldest first."""
    return list(
        session.exec(
            select(LabelEdit)
            .where(
                LabelEdit.episode_id == episode_id,
                LabelEdit.undone_at.is_(None),  # type: ignore[union-attr]
                LabelEdit.dropped.is_(False),
            )
            .order_by(LabelEdit.id)
        ).all()
    )  # type: ignore[attr-defined]


def effective(session: Session, episode_id: int) -> Labels:
    """Recorded commands with every active edit applied in order."""
    rows = session.exec(
        select(Frame.index, Frame.command)
        .where(Frame.episode_id == episode_id)
        .order_by(Frame.index)
    ).all()
    index = np.array([r[0] for r in rows], dtype=np.int64)
    recorded = np.array([r[1] for r in rows], dtype=np.float32)
    command, included, tags = recorded.copy(), np.ones(len(rows), dtype=bool), []
    for e in active_edits(session, episode_id):
        sel = (index >= e.start) & (index <= e.end)
        if e.kind == "command":
            command[sel] = float(e.value["command"])
        elif e.kind in ("exclude", "include"):
            included[sel] = e.kind == "include"
        elif e.kind == "trim":
            included[(index < e.start) | (index > e.end)] = False
        elif e.kind == "tag":
            tags.append({"start": e.start, "end": e.end, "tag": e.value["tag"], "edit": e.id})
    return Labels(index=index, recorded=recorded, command=command, included=included, tags=tags)


def add_edit(
    session: Session,
    *,
    episode_id: int,
    kind: EditKind,
    start: int,
    end: int,
    value: dict,
    author: str | None,
    frames: int,
    commands: tuple[float, ...],
) -> LabelEdit:
    """Validate and store an edit; undone edits can no longer be redone afterwards."""
    if kind not in EDIT_KINDS:
        raise EditError(f"kind: must be one of {', '.join(EDIT_KINDS)}")
    if not 0 <= start <= end < frames:
        raise EditError(
            f"start, end: need 0 <= start <= end < {frames} (the episode's frames), "
            f"got {start}..{end}"
        )
    if kind == "command" and value.get("command") not in commands:
        raise EditError(f"value.command: must be one of {list(commands)}")
    if kind == "tag" and not (isinstance(value.get("tag"), str) and 0 < len(value["tag"]) <= 64):
        raise EditError("value.tag: a text of 1 to 64 characters")
    for e in session.exec(
        select(LabelEdit).where(
            LabelEdit.episode_id == episode_id, LabelEdit.undone_at.is_not(None)
        )
    ).all():  # type: ignore[union-attr]
        e.dropped = True
        session.add(e)
    edit = LabelEdit(
        episode_id=episode_id, kind=kind, start=start, end=end, value=value, author=author
    )
    session.add(edit)
    session.commit()
    session.refresh(edit)
    return edit


def undo(session: Session, episode_id: int) -> LabelEdit | None:
    """Undo the newest active edit; returns it, or None when there is nothing to undo."""
    edits = active_edits(session, episode_id)
    if not edits:
        return None
    edit = edits[-1]
    edit.undone_at = datetime.now(UTC)
    session.add(edit)
    session.commit()
    return edit


def redo(session: Session, episode_id: int) -> LabelEdit | None:
    """Redo the most recently undone edit, if a newer edit has not dropped it."""
    edit = session.exec(
        select(LabelEdit)
        .where(
            LabelEdit.episode_id == episode_id,
            LabelEdit.undone_at.is_not(None),  # type: ignore[union-attr]
            LabelEdit.dropped.is_(False),
        )
        .order_by(LabelEdit.undone_at.desc())
    ).first()  # type: ignore[attr-defined, union-attr]
    if edit is None:
        return None
    edit.undone_at = None
    session.add(edit)
    session.commit()
    return edit
