"""Export episodes with their effective labels (excluded frames dropped).

LeRobot-style (`--format lerobot`):
    meta/info.json                       fps, features, totals
    meta/episodes.jsonl                  one line per episode: index, length, source id, tags
    data/chunk-000/episode_NNNNNN.parquet
        index, episode_index, frame_index, timestamp, action (effective command, degrees),
        observation.state [x, y, yaw_deg, roll_deg, pitch_deg], observation.depth_grid [96],
        observation.expert [4], observation.images.rgb / .depth (relative image paths),
        next.done, source_frame_index
    images/observation.images.rgb/episode_NNNNNN/frame_NNNNNN.jpg     (as recorded)
    images/observation.images.depth/episode_NNNNNN/frame_NNNNNN.png   (16-bit, millimetres)

robomimic-style HDF5 (`--format hdf5`), one file `dataset.hdf5`:
    data/demo_N/actions (T, 1)            effective commands, degrees
    data/demo_N/dones (T,)
    data/demo_N/obs/depth_grid (T, 96), obs/expert (T, 4), obs/pose (T, 5),
    data/demo_N/obs/rgb (T, 240, 320, 3) uint8, obs/depth_mm (T, 240, 320) uint16
    data/demo_N attrs: num_samples, source_episode_id, world, tags
    mask/train, mask/valid, mask/test     demo names by the episodes' split
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from sqlalchemy import Engine
from sqlmodel import Session, select

from rdlnav.data.labels import effective
from rdlnav.data.tables import Episode, Frame

__all__ = ["ExportError", "ExportResult", "export_episodes"]


class ExportError(ValueError):
    """The export cannot be made as asked; the message names the episode or folder."""


ExportFormat = Literal["lerobot", "hdf5"]
FPS = 2.5


@dataclass(frozen=True, kw_only=True)
class ExportResult:
    """What an export wrote."""

    path: str
    format: str
    episodes: int
    frames: int


@dataclass(frozen=True, kw_only=True)
class _Ep:
    episode: Episode
    frames: list[Frame]
    actions: np.ndarray


def _episodes(session: Session, ids: list[int]) -> list[_Ep]:
    out = []
    for ep_id in ids:
        ep = session.get(Episode, ep_id)
        if ep is None:
            raise ExportError(f"no episode {ep_id}")
        labels = effective(session, ep_id)
        keep = {
            int(i): float(c)
            for i, c, inc in zip(labels.index, labels.command, labels.included, strict=True)
            if inc
        }
        frames = [
            f
            for f in session.exec(
                select(Frame).where(Frame.episode_id == ep_id).order_by(Frame.index)
            ).all()
            if f.index in keep
        ]
        if frames:
            out.append(
                _Ep(
                    episode=ep,
                    frames=frames,
                    actions=np.array([keep[f.index] for f in frames], np.float32),
                )
            )
    return out


def _pose(f: Frame) -> list[float]:
    return [f.x, f.y, f.yaw_deg, f.roll_deg, f.pitch_deg]


def _lerobot(eps: list[_Ep], out: Path) -> int:
    import pyarrow as pa
    import pyarrow.parquet as pq

    total = 0
    (out / "meta").mkdir(parents=True, exist_ok=True)
    lines = []
    for n, e in enumerate(eps):
        rgb_dir = out / "images" / "observation.images.rgb" / f"episode_{n:06d}"
        depth_dir = out / "images" / "observation.images.depth" / f"episode_{n:06d}"
        rgb_dir.mkdir(parents=True, exist_ok=True)
        depth_dir.mkdir(parents=True, exist_ok=True)
        ext = "jpg" if e.episode.color_format == "jpeg" else "png"
        cols: dict[str, list] = {
            k: []
            for k in (
                "index",
                "episode_index",
                "frame_index",
                "timestamp",
                "action",
                "observation.state",
                "observation.depth_grid",
                "observation.expert",
                "observation.images.rgb",
                "observation.images.depth",
                "next.done",
                "source_frame_index",
            )
        }
        for i, f in enumerate(e.frames):
            rgb_path = rgb_dir / f"frame_{i:06d}.{ext}"
            depth_path = depth_dir / f"frame_{i:06d}.png"
            rgb_path.write_bytes(f.color)
            depth_path.write_bytes(f.depth_png)
            for key, value in (
                ("index", total + i),
                ("episode_index", n),
                ("frame_index", i),
                ("timestamp", i / FPS),
                ("action", float(e.actions[i])),
                ("observation.state", _pose(f)),
                ("observation.depth_grid", np.frombuffer(f.grid, "<f4").tolist()),
                ("observation.expert", np.frombuffer(f.expert, "<f4").tolist()),
                ("observation.images.rgb", str(rgb_path.relative_to(out))),
                ("observation.images.depth", str(depth_path.relative_to(out))),
                ("next.done", i == len(e.frames) - 1),
                ("source_frame_index", f.index),
            ):
                cols[key].append(value)
        chunk = out / "data" / "chunk-000"
        chunk.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table(cols), chunk / f"episode_{n:06d}.parquet")
        lines.append(
            json.dumps(
                {
                    "episode_index": n,
                    "length": len(e.frames),
                    "source_episode_id": e.episode.id,
                    "world": e.episode.world,
                    "tags": e.episode.tags,
                    "split": e.episode.split,
                }
            )
        )
        total += len(e.frames)
    (out / "meta" / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    info = {
        "codebase_version": "v2.0",
        "robot_type": "pioneer3at-sim",
        "fps": FPS,
        "total_episodes": len(eps),
        "total_frames": total,
        "data_path": "data/chunk-000/episode_{episode_index:06d}.parquet",
        "features": {
            "action": {"dtype": "float32", "shape": [1], "names": ["heading_change_deg"]},
            "observation.state": {
                "dtype": "float32",
                "shape": [5],
                "names": ["x", "y", "yaw_deg", "roll_deg", "pitch_deg"],
            },
            "observation.depth_grid": {"dtype": "float32", "shape": [96]},
            "observation.expert": {"dtype": "float32", "shape": [4]},
            "observation.images.rgb": {"dtype": "image", "shape": [240, 320, 3]},
            "observation.images.depth": {"dtype": "image", "shape": [240, 320], "unit": "mm"},
        },
    }
    (out / "meta" / "info.json").write_text(json.dumps(info, indent=2))
    return total


def _hdf5(eps: list[_Ep], out: Path) -> int:
    import h5py

    out.mkdir(parents=True, exist_ok=True)
    total = 0
    masks: dict[str, list[str]] = {"train": [], "valid": [], "test": []}
    with h5py.File(out / "dataset.hdf5", "w") as h5:
        data = h5.create_group("data")
        for n, e in enumerate(eps):
            g = data.create_group(f"demo_{n}")
            obs = g.create_group("obs")
            g.create_dataset("actions", data=e.actions[:, None])
            dones = np.zeros(len(e.frames), dtype=np.uint8)
            dones[-1] = 1
            g.create_dataset("dones", data=dones)
            obs.create_dataset(
                "depth_grid", data=np.stack([np.frombuffer(f.grid, "<f4") for f in e.frames])
            )
            obs.create_dataset(
                "expert", data=np.stack([np.frombuffer(f.expert, "<f4") for f in e.frames])
            )
            obs.create_dataset("pose", data=np.array([_pose(f) for f in e.frames], np.float32))
            rgb = np.stack(
                [
                    cv2.cvtColor(
                        cv2.imdecode(np.frombuffer(f.color, np.uint8), cv2.IMREAD_COLOR),
                        cv2.COLOR_BGR2RGB,
                    )
                    for f in e.frames
                ]
            )
            depth = np.stack(
                [
                    cv2.imdecode(np.frombuffer(f.depth_png, np.uint8), cv2.IMREAD_UNCHANGED)
                    for f in e.frames
                ]
            )
            obs.create_dataset("rgb", data=rgb, compression="gzip", chunks=(1, *rgb.shape[1:]))
            obs.create_dataset(
                "depth_mm", data=depth, compression="gzip", chunks=(1, *depth.shape[1:])
            )
            g.attrs.update(
                num_samples=len(e.frames),
                source_episode_id=e.episode.id,
                world=e.episode.world,
                tags=json.dumps(e.episode.tags),
            )
            split = {"val": "valid"}.get(e.episode.split or "", e.episode.split or "")
            if split in masks:
                masks[split].append(f"demo_{n}")
            total += len(e.frames)
        data.attrs.update(
            total=total, env_args=json.dumps({"env_name": "rdlnav", "action": "heading_change_deg"})
        )
        mask = h5.create_group("mask")
        for name, demos in masks.items():
            mask.create_dataset(name, data=np.array(demos, dtype="S"))
    return total


def export_episodes(
    engine: Engine, *, episode_ids: list[int], fmt: ExportFormat, out: Path
) -> ExportResult:
    """Write the episodes in `fmt` under `out`; returns the counts written."""
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out} is not empty; choose a new --out folder")
    with Session(engine) as session:
        eps = _episodes(session, episode_ids)  # every id checked before anything is written
        frames = _lerobot(eps, out) if fmt == "lerobot" else _hdf5(eps, out)
    return ExportResult(path=str(out), format=fmt, episodes=len(eps), frames=frames)
