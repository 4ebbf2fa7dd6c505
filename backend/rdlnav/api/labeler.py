"""The labeler's API: episode table and bulk actions, tracks, frame images, label edits."""

from __future__ import annotations

from collections import Counter
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Literal

import cv2
import numpy as np
import torch
from fastapi import APIRouter, HTTPException, Request, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlmodel import Session, select

from rdlnav.api.deps import MAX_ROW_ID, DbDep, FrameIndex, RowId, RowIdItem
from rdlnav.api.routes import run_command
from rdlnav.control import COMMANDS, ExpertController
from rdlnav.data import Episode, Frame, LabelEdit
from rdlnav.data.labels import EditError, add_edit, effective, redo, undo
from rdlnav.learning import Autoencoder, AutoencoderCfg, list_models
from rdlnav.learning.registry import current_layout, load_tensors
from rdlnav.live.commands import Replay
from rdlnav.live.snapshots import depth_colormap
from rdlnav.sim import FAILURE_KEYS
from rdlnav.world import list_worlds, load_world

__all__ = ["router"]

router = APIRouter(prefix="/api/episodes")


class BulkRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    ids: list[RowIdItem] = Field(min_length=1, max_length=10_000)
    action: Literal["tag", "untag", "split", "delete", "restore"]
    value: str | None = Field(default=None, max_length=64)


class EditRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["command", "exclude", "include", "trim", "tag"]
    start: int = Field(ge=0, le=MAX_ROW_ID)
    end: int = Field(ge=0, le=MAX_ROW_ID)
    command: float | None = None
    tag: str | None = Field(default=None, max_length=64)
    author: str | None = Field(default=None, max_length=100)


def _episode(db: Session, episode_id: int) -> Episode:
    ep = db.get(Episode, episode_id)
    if ep is None:
        raise HTTPException(404, f"no episode {episode_id}")
    return ep


@router.get("/table")
def table(
    db: DbDep,
    world: str | None = None,
    status: str | None = None,
    tag: str | None = None,
    split: str | None = None,
    deleted: bool = False,
    sort: Literal["id", "-id", "frames", "-frames", "world", "started_at", "-started_at"] = "-id",
) -> list[dict[str, Any]]:
    """Episodes with failure counts and a command histogram, filtered and sorted."""
    eps = db.exec(select(Episode)).all()
    rows = []
    for ep in eps:
        if (
            (ep.deleted_at is not None) != deleted
            or (world and ep.world != world)
            or (status and ep.status != status)
            or (split and ep.split != split)
            or (tag and tag not in (ep.tags or []))
        ):
            continue
        flags = db.exec(
            select(*(getattr(Frame, k) for k in FAILURE_KEYS), Frame.command).where(
                Frame.episode_id == ep.id
            )
        ).all()
        counts = {k: int(sum(r[i] for r in flags)) for i, k in enumerate(FAILURE_KEYS)}
        hist = Counter(float(r[-1]) for r in flags)
        duration = ep.frames * ep.control_period_s  # simulated time; collect runs faster
        rows.append(
            {
                "id": ep.id,
                "world": ep.world,
                "driver": ep.driver,
                "operator": ep.operator,
                "started_at": ep.started_at.isoformat(),
                "duration_s": duration,
                "frames": ep.frames,
                "status": ep.status,
                "tags": ep.tags,
                "split": ep.split,
                "deleted": ep.deleted_at is not None,
                "failures": counts,
                "commands": {str(int(c)): hist.get(c, 0) for c in COMMANDS.values},
            }
        )
    key, reverse = sort.lstrip("-"), sort.startswith("-")
    return sorted(rows, key=lambda r: (r[key] is None, r[key]), reverse=reverse)


@router.post("/bulk")
def bulk(body: BulkRequest, db: DbDep) -> dict[str, Any]:
    """Tag, untag, set the split of, soft-delete or restore many episodes at once."""
    if body.action in ("tag", "untag", "split") and not body.value:
        raise HTTPException(422, f"value: {body.action} needs a value")
    if body.action == "split" and body.value not in ("train", "val", "test", "none"):
        raise HTTPException(422, "value: split must be train, val, test or none")
    changed = []
    for episode_id in body.ids:
        ep = _episode(db, episode_id)
        if body.action == "tag" and body.value not in ep.tags:
            ep.tags = [*ep.tags, body.value]
        elif body.action == "untag":
            ep.tags = [t for t in ep.tags if t != body.value]
        elif body.action == "split":
            ep.split = None if body.value == "none" else body.value
        elif body.action == "delete":
            ep.deleted_at = ep.deleted_at or datetime.now(UTC)
        elif body.action == "restore":
            ep.deleted_at = None
        db.add(ep)
        changed.append(episode_id)
    db.commit()
    return {"changed": changed}


@router.get("/{episode_id}/tracks")
def tracks(episode_id: RowId, db: DbDep) -> dict[str, Any]:
    """Every per-frame track of an episode in one response (for the whole timeline)."""
    _episode(db, episode_id)
    cols = (
        Frame.index,
        Frame.t,
        Frame.command,
        Frame.applied,
        Frame.x,
        Frame.y,
        Frame.yaw_deg,
        Frame.roll_deg,
        Frame.pitch_deg,
        Frame.wall_distance_m,
        Frame.route_s,
        Frame.reset,
        *(getattr(Frame, k) for k in FAILURE_KEYS),
    )
    rows = db.exec(select(*cols).where(Frame.episode_id == episode_id).order_by(Frame.index)).all()
    names = [
        "index",
        "t",
        "recorded",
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
    ]
    out: dict[str, Any] = {n: [r[i] for r in rows] for i, n in enumerate(names)}
    labels = effective(db, episode_id)
    out["command"] = labels.command.tolist()
    out["included"] = labels.included.tolist()
    out["segment_tags"] = labels.tags
    return out


@router.get("/{episode_id}/frames/{index}/{image}")
def frame_image(
    episode_id: RowId,
    index: FrameIndex,
    db: DbDep,
    image: Literal["rgb.jpg", "depth.png", "depth.jpg"],
) -> Response:
    """A frame's colour image, its lossless depth (16-bit PNG, mm) or a colour-mapped depth."""
    ep = _episode(db, episode_id)
    frame = db.exec(
        select(Frame.color, Frame.depth_png).where(
            Frame.episode_id == episode_id, Frame.index == index
        )
    ).first()
    if frame is None:
        raise HTTPException(404, f"episode {episode_id} has no frame {index}")
    color, depth = frame
    if image == "rgb.jpg":
        kind = "image/jpeg" if ep.color_format == "jpeg" else "image/png"
        return Response(color, media_type=kind, headers={"Cache-Control": "max-age=3600"})
    if image == "depth.png":
        return Response(depth, media_type="image/png")
    mm = cv2.imdecode(np.frombuffer(depth, np.uint8), cv2.IMREAD_UNCHANGED)
    ok, buf = cv2.imencode(".jpg", depth_colormap(mm / 1000.0, 6.0))
    return Response(
        buf.tobytes(), media_type="image/jpeg", headers={"Cache-Control": "max-age=3600"}
    )


@router.get("/{episode_id}/grid/{index}")
def frame_grid(episode_id: RowId, index: int, db: DbDep, request: Request) -> dict[str, Any]:
    """The frame's 96-value depth grid, and its reconstruction by the newest autoencoder."""
    _episode(db, episode_id)
    row = db.exec(
        select(Frame.grid, Frame.guide_cells).where(
            Frame.episode_id == episode_id, Frame.index == index
        )
    ).first()
    if row is None:
        raise HTTPException(404, f"episode {episode_id} has no frame {index}")
    grid = np.frombuffer(row[0], "<f4").astype(np.float32)
    cells = np.frombuffer(row[1], np.uint8).astype(bool).reshape(6, 8)
    out: dict[str, Any] = {
        "grid": grid.tolist(),
        "guide_cells": cells.tolist(),
        "reconstruction": None,
        "autoencoder": None,
    }
    ae = _autoencoder(request.app.state.models_dir)
    if ae is not None:
        record, net, mean, std = ae
        with torch.no_grad():
            z = torch.from_numpy(((grid - mean) / std)[None])
            recon = net(z)[0].numpy() * std + mean
        out |= {"reconstruction": recon.tolist(), "autoencoder": record.id}
    return out


def _autoencoder(models_dir: Path):  # noqa: ANN202
    """The newest autoencoder for the running feature layout, or None."""
    layout = current_layout()["hash"]
    for rec in list_models(models_dir, kind="autoencoder"):
        if rec.layout.get("hash") != layout:
            continue
        key = (rec.id, rec.path)
        if key not in _AE_CACHE:
            net = Autoencoder(AutoencoderCfg(widths=tuple(rec.config["autoencoder"]["widths"])))
            tensors = load_tensors(rec)
            net.encoder.load_state_dict(
                {k[8:]: v for k, v in tensors.items() if k.startswith("encoder.")}
            )
            net.decoder.load_state_dict(
                {k[8:]: v for k, v in tensors.items() if k.startswith("decoder.")}
            )
            net.eval()
            _AE_CACHE[key] = (
                rec,
                net,
                np.array(rec.normalisation["grid_mean"], np.float32),
                np.array(rec.normalisation["grid_std"], np.float32),
            )
        return _AE_CACHE[key]
    return None


_AE_CACHE: dict[tuple[str, str], Any] = {}


def _edit_public(e: LabelEdit) -> dict[str, Any]:
    return {
        "id": e.id,
        "kind": e.kind,
        "start": e.start,
        "end": e.end,
        "value": e.value,
        "author": e.author,
        "created_at": e.created_at.isoformat(),
        "undone": e.undone_at is not None,
        "dropped": e.dropped,
    }


@lru_cache(maxsize=4)
def _world(name: str):  # noqa: ANN202 (BuiltWorld)
    if name not in list_worlds():
        raise HTTPException(404, f"world {name!r} is not a world file in worlds/")
    return load_world(name)


@router.get("/{episode_id}/expert")
def expert_track(episode_id: RowId, db: DbDep) -> dict[str, Any]:
    """The privileged expert's command for every frame, from the recorded poses."""
    ep = _episode(db, episode_id)
    world = _world(ep.world)
    expert = ExpertController(world)
    rows = db.exec(
        select(Frame.x, Frame.y, Frame.yaw_deg, Frame.route_s, Frame.wall_distance_m)
        .where(Frame.episode_id == episode_id)
        .order_by(Frame.index)
    ).all()
    commands = [
        expert.clean_command(
            SimpleNamespace(  # type: ignore[arg-type]
                pose=SimpleNamespace(x=x, y=y, yaw_deg=yaw), route_s=s, wall_distance_m=d
            )
        )
        for x, y, yaw, s, d in rows
    ]
    return {"command": commands}


@router.get("/{episode_id}/edits")
def list_edits(episode_id: RowId, db: DbDep) -> list[dict[str, Any]]:
    _episode(db, episode_id)
    rows = db.exec(
        select(LabelEdit).where(LabelEdit.episode_id == episode_id).order_by(LabelEdit.id)
    ).all()
    return [_edit_public(e) for e in rows]


@router.post("/{episode_id}/edits", status_code=201)
def create_edit(episode_id: RowId, body: EditRequest, db: DbDep) -> dict[str, Any]:
    ep = _episode(db, episode_id)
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
    return _edit_public(edit)


@router.post("/{episode_id}/undo")
def undo_edit(episode_id: RowId, db: DbDep) -> dict[str, Any]:
    _episode(db, episode_id)
    edit = undo(db, episode_id)
    if edit is None:
        raise HTTPException(409, "nothing to undo")
    return _edit_public(edit)


@router.post("/{episode_id}/redo")
def redo_edit(episode_id: RowId, db: DbDep) -> dict[str, Any]:
    _episode(db, episode_id)
    edit = redo(db, episode_id)
    if edit is None:
        raise HTTPException(409, "nothing to redo")
    return _edit_public(edit)


@router.post("/{episode_id}/replay")
async def replay(episode_id: RowId, db: DbDep, request: Request) -> dict[str, Any]:
    """Replay the episode in the 3D view of the drive page, from its recorded poses."""
    ep = _episode(db, episode_id)
    rows = db.exec(
        select(Frame.qpos).where(Frame.episode_id == episode_id).order_by(Frame.index)
    ).all()
    qpos = [np.frombuffer(q, "<f8").copy() for q in rows]
    live = request.app.state.live
    await run_command(live, Replay(episode_id=episode_id, world=ep.world, qpos=qpos))
    return {
        "episode_id": episode_id,
        "frames": len(qpos),
        "seconds": len(qpos) * ep.control_period_s,
    }
