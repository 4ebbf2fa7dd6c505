"""An episode's frames: every per-frame track, frame images, depth grids with their
autoencoder reconstruction, and the expert's command along the recorded poses."""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Literal

import cv2
import numpy as np
from fastapi import APIRouter, HTTPException, Response

from rdlnav.api.deps import DbDep, FrameIndex, LiveDep, ModelsDirDep, RowId, get_episode
from rdlnav.api.routes.worlds import world_file
from rdlnav.api.schemas import ExpertTrack, GridPreview
from rdlnav.control import TrackPoint
from rdlnav.control import expert_track as expert_commands
from rdlnav.data import queries
from rdlnav.learning.previews import latest_autoencoder
from rdlnav.live.snapshots import depth_colormap
from rdlnav.world import BuiltWorld, load_world

__all__ = ["router"]

router = APIRouter(prefix="/api/episodes")
_CACHED = {"Cache-Control": "max-age=3600"}  # a recorded frame never changes


@router.get("/{episode_id}/tracks")
def tracks(episode_id: RowId, db: DbDep) -> dict[str, Any]:
    """Every per-frame track of an episode in one response (for the whole timeline)."""
    get_episode(db, episode_id)
    return queries.episode_tracks(session=db, episode_id=episode_id)


@router.get("/{episode_id}/frames/{index}/{image}")
def frame_image(
    episode_id: RowId,
    index: FrameIndex,
    db: DbDep,
    image: Literal["rgb.jpg", "depth.png", "depth.jpg"],
) -> Response:
    """A frame's colour image, its lossless depth (16-bit PNG, mm) or a colour-mapped depth."""
    ep = get_episode(db, episode_id)
    found = queries.frame_images(session=db, episode_id=episode_id, index=index)
    if found is None:
        raise HTTPException(404, f"episode {episode_id} has no frame {index}")
    color, depth = found
    if image == "rgb.jpg":
        kind = "image/jpeg" if ep.color_format == "jpeg" else "image/png"
        return Response(color, media_type=kind, headers=_CACHED)
    if image == "depth.png":
        return Response(depth, media_type="image/png")
    mm = cv2.imdecode(np.frombuffer(depth, np.uint8), cv2.IMREAD_UNCHANGED)
    _, buf = cv2.imencode(".jpg", depth_colormap(mm / 1000.0, 6.0))
    return Response(buf.tobytes(), media_type="image/jpeg", headers=_CACHED)


@router.get("/{episode_id}/grid/{index}")
def frame_grid(
    episode_id: RowId, index: FrameIndex, db: DbDep, models_dir: ModelsDirDep
) -> GridPreview:
    """The frame's 96-value depth grid, and its reconstruction by the newest autoencoder."""
    get_episode(db, episode_id)
    found = queries.frame_grid(session=db, episode_id=episode_id, index=index)
    if found is None:
        raise HTTPException(404, f"episode {episode_id} has no frame {index}")
    grid, cells = found
    ae = latest_autoencoder(models_dir)
    return GridPreview(
        grid=grid.tolist(),
        guide_cells=cells.tolist(),
        reconstruction=None if ae is None else ae.reconstruct(grid).tolist(),
        autoencoder=None if ae is None else ae.record.id,
    )


@lru_cache(maxsize=4)
def _world(ref: str) -> BuiltWorld:
    """A world by what `world_file` gave for it (a name or a file the server loaded)."""
    return load_world(ref)


@router.get("/{episode_id}/expert")
def expert_track(episode_id: RowId, db: DbDep, live: LiveDep) -> ExpertTrack:
    """The privileged expert's command for every frame, from the recorded poses, on the world
    the episode was recorded on (of worlds/, generated, or the served world file)."""
    ep = get_episode(db, episode_id)
    poses = queries.episode_poses(session=db, episode_id=episode_id)
    world = _world(world_file(ep.world, live, status=404))
    return ExpertTrack(command=expert_commands(world, [TrackPoint(**p) for p in poses]))
