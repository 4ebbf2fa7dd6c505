"""Episodes: the list, the labeler's table and bulk actions, export, and replay in 3D."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from fastapi import APIRouter, HTTPException, Request

from rdlnav.api.commands import run_command
from rdlnav.api.deps import DbDep, EngineDep, RowId, Text, get_episode
from rdlnav.api.routes.worlds import world_ref
from rdlnav.api.schemas import (
    BulkDone,
    BulkRequest,
    EpisodePublic,
    EpisodeRow,
    ExportDone,
    ExportRequest,
    ReplayStarted,
)
from rdlnav.control import COMMANDS
from rdlnav.data.export import ExportError, export_episodes
from rdlnav.data.queries import (
    BulkError,
    EpisodeNotFound,
    EpisodeSort,
    bulk_update,
    episode_qpos,
    episode_table,
    list_episodes,
)
from rdlnav.learning import parse_selector
from rdlnav.learning.dataset import SelectorError, select_episode_ids
from rdlnav.live.commands import Replay
from rdlnav.settings import get_settings

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.get("/episodes")
def episodes(db: DbDep, limit: int = 200) -> list[EpisodePublic]:
    """The newest episodes that are not deleted (at most `limit`, 1 to 1000)."""
    rows = list_episodes(session=db, limit=min(max(limit, 1), 1000))
    return [EpisodePublic.model_validate(e, from_attributes=True) for e in rows]


@router.get("/episodes/table")
def table(
    db: DbDep,
    world: Text | None = None,
    status: Text | None = None,
    tag: Text | None = None,
    split: Text | None = None,
    deleted: bool = False,
    sort: EpisodeSort = "-id",
) -> list[EpisodeRow]:
    """Episodes with failure counts and a command histogram, filtered and sorted."""
    return episode_table(
        session=db,
        commands=COMMANDS.values,
        world=world,
        status=status,
        tag=tag,
        split=split,
        deleted=deleted,
        sort=sort,
    )


@router.post("/episodes/bulk")
def bulk(body: BulkRequest, db: DbDep) -> BulkDone:
    """Tag, untag, set the split of, soft-delete or restore many episodes at once."""
    try:
        changed = bulk_update(session=db, ids=body.ids, action=body.action, value=body.value)
    except BulkError as e:
        raise HTTPException(422, str(e)) from None
    except EpisodeNotFound as e:
        raise HTTPException(404, str(e)) from None
    return BulkDone(changed=changed)


def _export_folder(fmt: str) -> Path:
    """A new folder under datasets/exports/ named by format and time."""
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    base = get_settings().datasets_dir / "exports" / f"{fmt}-{stamp}"
    out, n = base, 1
    while out.exists():  # two exports within a second get folders of their own
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    return out


@router.post("/export")
def export(body: ExportRequest, engine: EngineDep) -> ExportDone:
    """Export episodes (ids, or a selector; default all) into datasets/exports/."""
    try:
        ids = body.ids if body.ids else select_episode_ids(engine, parse_selector(body.episodes))
    except SelectorError as e:
        raise HTTPException(422, f"episodes: {e}") from None
    out = _export_folder(body.format)
    try:
        result = export_episodes(engine, episode_ids=ids, fmt=body.format, out=out)
    except ExportError as e:
        raise HTTPException(404, str(e)) from None
    except OSError as e:
        raise HTTPException(507, f"export to {out} failed: {e}") from None
    return ExportDone(**vars(result))


@router.post("/episodes/{episode_id}/replay")
async def replay(episode_id: RowId, db: DbDep, request: Request) -> ReplayStarted:
    """Replay the episode in the 3D view of the drive page, from its recorded poses."""
    ep = get_episode(db, episode_id)
    qpos = episode_qpos(session=db, episode_id=episode_id)
    live = request.app.state.live
    # A world file the server loaded itself (the served world outside worlds/) counts too.
    world = world_ref(ep.world, status=404, live=live)
    await run_command(live, Replay(episode_id=episode_id, world=world, qpos=qpos))
    return ReplayStarted(
        episode_id=episode_id, frames=len(qpos), seconds=len(qpos) * ep.control_period_s
    )
