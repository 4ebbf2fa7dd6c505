"""Label edits of an episode: list, add, undo and redo (edits are kept, never overwritten)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException

from rdlnav.api.deps import DbDep, RowId, get_episode
from rdlnav.api.schemas import EditPublic, EditRequest
from rdlnav.control import COMMANDS
from rdlnav.data.labels import EditError, add_edit, redo, undo
from rdlnav.data.queries import episode_edits

__all__ = ["router"]

router = APIRouter(prefix="/api/episodes")


@router.get("/{episode_id}/edits")
def list_edits(episode_id: RowId, db: DbDep) -> list[EditPublic]:
    """Every edit of the episode, oldest first, undone and dropped ones included."""
    get_episode(db, episode_id)
    return [EditPublic.of(e) for e in episode_edits(session=db, episode_id=episode_id)]


@router.post("/{episode_id}/edits", status_code=201)
def create_edit(episode_id: RowId, body: EditRequest, db: DbDep) -> EditPublic:
    """Relabel, exclude, include, trim or tag frames start..end."""
    ep = get_episode(db, episode_id)
    value: dict[str, Any] = {}
    if body.kind == "command":
        value = {"command": body.command}
    elif body.kind == "tag":
        value = {"tag": body.tag}
    try:
        edit = add_edit(
            db,
            episode_id=episode_id,
            kind=body.kind,
            start=body.start,
            end=body.end,
            value=value,
            author=body.author,
            frames=ep.frames,
            commands=COMMANDS.values,
        )
    except EditError as e:
        raise HTTPException(422, str(e)) from None
    return EditPublic.of(edit)


@router.post("/{episode_id}/undo")
def undo_edit(episode_id: RowId, db: DbDep) -> EditPublic:
    """Undo the newest edit in force."""
    get_episode(db, episode_id)
    edit = undo(db, episode_id)
    if edit is None:
        raise HTTPException(409, "nothing to undo")
    return EditPublic.of(edit)


@router.post("/{episode_id}/redo")
def redo_edit(episode_id: RowId, db: DbDep) -> EditPublic:
    """Redo the edit undone last, unless a newer edit dropped it."""
    get_episode(db, episode_id)
    edit = redo(db, episode_id)
    if edit is None:
        raise HTTPException(409, "nothing to redo")
    return EditPublic.of(edit)
