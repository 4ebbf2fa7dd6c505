"""The HTTP API: thin routes that validate, enqueue a command or read the database."""

from __future__ import annotations

import asyncio
from datetime import UTC, datetime
from typing import Any, Literal

from fastapi import APIRouter, HTTPException, Request
from pydantic import BaseModel, ConfigDict, Field
from sqlmodel import select

from rdlnav.api.deps import DbDep, LiveDep, RowIdItem
from rdlnav.api.schemas import (
    ControlRequest,
    DriveRequest,
    EpisodePublic,
    Health,
    RecordingStart,
    RecordingStarted,
    RecordingStopped,
    StatePublic,
    WorldRequest,
)
from rdlnav.data import Episode, StorageError
from rdlnav.data.export import ExportError, export_episodes
from rdlnav.learning import parse_selector
from rdlnav.learning.dataset import SelectorError, select_episode_ids
from rdlnav.live import DRIVERS, LiveSession, SessionError
from rdlnav.live import commands as cmd
from rdlnav.settings import get_settings
from rdlnav.world import WorldFileError, list_worlds, load_world

__all__ = ["router", "run_command"]

router = APIRouter(prefix="/api")


async def run_command(live: LiveSession, command: cmd.Command, timeout: float = 60.0) -> Any:
    """Enqueue a command and await its result; refusals become HTTP errors."""
    live.submit(command)
    try:
        return await asyncio.wait_for(asyncio.wrap_future(command.reply), timeout)
    except SessionError as e:
        raise HTTPException(409, str(e)) from None
    except StorageError as e:
        raise HTTPException(507, str(e)) from None
    except WorldFileError as e:
        raise HTTPException(400, str(e)) from None
    except TimeoutError:
        raise HTTPException(504, "the simulation did not answer in time") from None


@router.get("/health")
def health(request: Request) -> Health:
    live: LiveSession = request.app.state.live
    world = live.world.spec.name if live.world else None
    return Health(status="ok" if live.alive else "degraded", simulation=live.alive, world=world)


@router.get("/state")
def state(live: LiveDep) -> StatePublic:
    return StatePublic.model_validate(live.state)


@router.post("/drive")
async def drive(body: DriveRequest, live: LiveDep) -> StatePublic:
    if body.driver not in DRIVERS and not body.driver.startswith("model:"):
        raise HTTPException(
            422,
            f"driver: unknown driver {body.driver!r}; choose one of "
            f"{', '.join(DRIVERS)} or model:ID",
        )
    await run_command(live, cmd.SetDriver(driver=body.driver))
    return StatePublic.model_validate(live.state)


@router.post("/control")
async def control(body: ControlRequest, live: LiveDep) -> StatePublic:
    await run_command(live, cmd.Action(kind=body.action))
    return StatePublic.model_validate(live.state)


@router.post("/recording/start")
async def recording_start(live: LiveDep, body: RecordingStart | None = None) -> RecordingStarted:
    body = body or RecordingStart()
    ep = await run_command(
        live, cmd.StartRecording(operator=body.operator, notes=body.notes, tags=body.tags)
    )
    return RecordingStarted(episode_id=ep)


@router.post("/recording/stop")
async def recording_stop(live: LiveDep) -> RecordingStopped:
    return RecordingStopped(**await run_command(live, cmd.StopRecording()))


@router.get("/episodes")
def episodes(db: DbDep, limit: int = 200) -> list[EpisodePublic]:
    rows = db.exec(
        select(Episode)
        .where(Episode.deleted_at.is_(None))  # type: ignore[union-attr]
        .order_by(Episode.id.desc())
        .limit(min(max(limit, 1), 1000))
    ).all()  # type: ignore[union-attr]
    return [EpisodePublic.model_validate(e, from_attributes=True) for e in rows]


@router.get("/worlds")
def worlds() -> list[str]:
    return list_worlds()


@router.post("/world")
async def switch_world(body: WorldRequest, live: LiveDep) -> StatePublic:
    if body.world not in list_worlds():
        raise HTTPException(
            404, f"world: no world named {body.world!r} in worlds/; known: {list_worlds()}"
        )
    await run_command(live, cmd.SwitchWorld(world=body.world), timeout=120)
    return StatePublic.model_validate(live.state)


def _rss_mb() -> float | None:
    """Resident memory now (Linux), in MB; None where /proc is not there."""
    import os

    try:
        pages = int(open("/proc/self/statm").read().split()[1])  # noqa: SIM115
    except (OSError, IndexError, ValueError):
        return None
    return round(pages * os.sysconf("SC_PAGE_SIZE") / 2**20, 1)


@router.get("/metrics")
async def metrics(request: Request, live: LiveDep) -> dict[str, float | int | None]:
    """Live figures: real-time factor, viewer pose updates, overrun ticks, tabs, and the
    server's threads, asyncio tasks and resident memory (what a leak would grow)."""
    import asyncio
    import resource
    import threading

    return {
        "threads": threading.active_count(),
        "tasks": len(asyncio.all_tasks()),
        "rss_mb": _rss_mb(),
        "max_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "real_time_factor": live.state.get("real_time_factor"),
        "viewer_updates_per_s": round(request.app.state.streamer.updates_per_s, 2),
        "tick_overruns": live.tick_overruns,
        "tabs": len(request.app.state.hub.clients),
    }


@router.get("/worlds/{name}/geometry")
def world_geometry(name: str) -> dict[str, Any]:
    """Route, pits, holes and extent of a world, for top-down maps."""
    if name not in list_worlds():
        raise HTTPException(404, f"world {name!r} is not a world file in worlds/")
    world = load_world(name)
    t = world.spec.terrain
    return {
        "route": world.route.vertices.round(3).tolist(),
        "extent": world.terrain.extent,
        "pits": [p.model_dump() for p in t.pits],
        "holes": [h.model_dump() for h in t.holes],
    }


class ExportRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    format: Literal["lerobot", "hdf5"]
    ids: list[RowIdItem] | None = Field(default=None, max_length=100_000)
    episodes: str | None = Field(default=None, max_length=500, description="a selector")


@router.post("/export")
def export(body: ExportRequest, request: Request) -> dict[str, Any]:
    """Export episodes (ids, or a selector; default all) into datasets/exports/."""
    engine = request.app.state.engine
    try:
        ids = body.ids if body.ids else select_episode_ids(engine, parse_selector(body.episodes))
    except SelectorError as e:
        raise HTTPException(422, f"episodes: {e}") from None
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    base = get_settings().datasets_dir / "exports" / f"{body.format}-{stamp}"
    out, n = base, 1
    while out.exists():  # two exports within a second get folders of their own
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    try:
        result = export_episodes(engine, episode_ids=ids, fmt=body.format, out=out)
    except ExportError as e:
        raise HTTPException(404, str(e)) from None
    except OSError as e:
        raise HTTPException(507, f"export to {out} failed: {e}") from None
    return vars(result)
