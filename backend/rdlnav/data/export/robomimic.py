"""A robomimic dataset: one HDF5 file with the keys robomimic's `SequenceDataset` reads.

    data                    attrs: total (frames), env_args (JSON: env_name, type, env_kwargs)
    data/demo_N             attrs: num_samples, source_episode_id, world, driver, tags (JSON)
    data/demo_N/actions     (T, 1) float32, the effective command, degrees
    data/demo_N/rewards     (T,) float32, zeros: the task is learned by imitation, no reward
    data/demo_N/dones       (T,) uint8, 1 on the last kept frame
    data/demo_N/obs/        depth_grid (T, 96), expert (T, 4), pose (T, 5) float32,
                            rgb (T, H, W, 3) uint8, depth_mm (T, H, W, 1) uint16 (0 = no return)
    data/demo_N/next_obs/   the same keys one frame later (the last frame repeats), stored as
                            virtual datasets over obs/, so they take no space
    mask/train, mask/valid, mask/test   demo names (bytes) by the episodes' split

env_args names the continuous Gymnasium environment (type 2, gym), whose action is this heading
change in degrees. robomimic's depth modality expects values in [0, 1]: depth_mm is the raw
millimetres, for a custom observation processor.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path

import h5py
import numpy as np

from rdlnav.data.export.frames import ExportEpisode, ExportError, depth_mm, rgb, state, vector
from rdlnav.data.tables import Frame

__all__ = ["ENV_NAME", "write_robomimic"]

ENV_NAME = "rdlnav/WallFollowContinuous-v0"
GYM_ENV_TYPE = 2
SPLITS = {"train": "train", "val": "valid", "valid": "valid", "test": "test"}
_LOW_DIM: dict[str, Callable[[Frame], object]] = {
    "depth_grid": lambda f: vector(f.grid),
    "expert": lambda f: vector(f.expert),
    "pose": state,
}


def _images(obs: h5py.Group, key: str, frames: list[Frame], read: Callable) -> None:
    """One image per frame into a gzip dataset chunked by frame."""
    first = read(frames[0])
    ds = obs.create_dataset(
        key,
        shape=(len(frames), *first.shape),
        dtype=first.dtype,
        chunks=(1, *first.shape),
        compression="gzip",
    )
    for i, f in enumerate(frames):
        ds[i] = read(f)


def _next_obs(demo: h5py.Group) -> None:
    """next_obs/<key> as virtual datasets: obs/<key> shifted by one, the last frame repeated."""
    nxt = demo.create_group("next_obs")
    for key, ds in demo["obs"].items():
        n = ds.shape[0]
        layout = h5py.VirtualLayout(shape=ds.shape, dtype=ds.dtype)
        source = h5py.VirtualSource(".", ds.name, shape=ds.shape, dtype=ds.dtype)
        if n > 1:
            layout[: n - 1] = source[1:n]
        layout[n - 1] = source[n - 1]
        nxt.create_virtual_dataset(key, layout)


def _demo(data: h5py.Group, name: str, e: ExportEpisode) -> None:
    g, n = data.create_group(name), len(e.frames)
    g.create_dataset("actions", data=e.actions[:, None])
    g.create_dataset("rewards", data=np.zeros(n, np.float32))
    dones = np.zeros(n, np.uint8)
    dones[-1] = 1
    g.create_dataset("dones", data=dones)
    obs = g.create_group("obs")
    for key, read in _LOW_DIM.items():
        obs.create_dataset(key, data=np.array([read(f) for f in e.frames], np.float32))
    _images(obs, "rgb", e.frames, rgb)
    _images(obs, "depth_mm", e.frames, lambda f: depth_mm(f)[..., None])
    _next_obs(g)
    ep = e.episode
    g.attrs.update(
        num_samples=n,
        source_episode_id=ep.id,
        world=ep.world,
        driver=ep.driver,
        tags=json.dumps(ep.tags),
    )


def write_robomimic(exported: Iterable[ExportEpisode], out: Path) -> tuple[int, int]:
    """Write `out/dataset.hdf5`; returns (demos, frames)."""
    out.mkdir(parents=True, exist_ok=True)
    masks: dict[str, list[str]] = {"train": [], "valid": [], "test": []}
    total, worlds = 0, []
    with h5py.File(out / "dataset.hdf5", "w", libver="latest") as h5:
        data = h5.create_group("data")
        for n, e in enumerate(exported):
            _demo(data, f"demo_{n}", e)
            split = SPLITS.get(e.episode.split or "")
            if split:
                masks[split].append(f"demo_{n}")
            total += len(e.frames)
            worlds.append(e.episode.world)
        if not worlds:
            raise ExportError("nothing to export: every frame of the selected episodes is excluded")
        kwargs = {"world": worlds[0]} if len(set(worlds)) == 1 else {}
        env_args = {"env_name": ENV_NAME, "type": GYM_ENV_TYPE, "env_kwargs": kwargs}
        data.attrs.update(total=total, env_args=json.dumps(env_args))
        mask = h5.create_group("mask")
        for name, demos in masks.items():
            mask.create_dataset(name, data=np.array(demos, dtype="S"))
    return len(worlds), total
