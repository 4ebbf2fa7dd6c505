"""The robomimic HDF5 export opened the way robomimic's `SequenceDataset` opens it: the demo list
from `data` or a `mask/<split>` filter key, `num_samples`, actions, rewards, dones, obs and
next_obs, and the env metadata in `data.attrs["env_args"]`."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

from rdlnav.cli import main
from rdlnav.gym import ENV_IDS
from tests.data import test_export
from tests.data.test_export import SPLITS, kept_frames

edited_db = test_export.edited_db  # the same recorded and edited database

OBS_KEYS = ("depth_grid", "expert", "pose", "rgb", "depth_mm")


def _export(db: str, out: Path) -> Path:
    assert main(["export", "--format", "hdf5", "--db", db, "--out", str(out)]) == 0
    return out / "dataset.hdf5"


def _demos(f: h5py.File, filter_key: str | None = None) -> list[str]:
    """The demo names as robomimic lists them, sorted by their number."""
    if filter_key is None:
        demos = list(f["data"].keys())
    else:
        demos = [e.decode("utf-8") for e in np.array(f[f"mask/{filter_key}"][:])]
    return sorted(demos, key=lambda d: int(d[5:]))


def test_hdf5_as_robomimic_reads_it(edited_db: str, tmp_path: Path) -> None:
    path = _export(edited_db, tmp_path / "h5")
    moved = tmp_path / "elsewhere" / "renamed.hdf5"  # next_obs must not point at the old path
    moved.parent.mkdir()
    path.rename(moved)
    with h5py.File(moved, "r", swmr=True, libver="latest") as f:
        demos = _demos(f)
        assert demos == ["demo_0", "demo_1", "demo_2"]
        assert [_demos(f, k) for k in ("train", "valid", "test")] == [[d] for d in demos]
        env = json.loads(f["data"].attrs["env_args"])
        assert env["env_name"] in ENV_IDS and env["type"] == 2
        assert env["env_kwargs"] == {"world": "tiny"}
        total = 0
        for ep_id, name in zip(SPLITS, demos, strict=True):
            want, demo = kept_frames(edited_db, ep_id), f[f"data/{name}"]
            n = int(demo.attrs["num_samples"])
            assert n == len(want.frames) and demo.attrs["source_episode_id"] == ep_id
            assert demo["actions"].shape == (n, 1)
            assert np.array_equal(demo["actions"][:, 0], want.commands)
            assert demo["rewards"].shape == (n,) and demo["dones"][:].tolist() == [0] * (n - 1) + [
                1
            ]
            for key in OBS_KEYS:
                obs, nxt = demo[f"obs/{key}"][()], demo[f"next_obs/{key}"][()]
                assert len(obs) == n and np.array_equal(nxt[:-1], obs[1:]), key
                assert np.array_equal(nxt[-1], obs[-1]), key
            pose = [[fr.x, fr.y, fr.yaw_deg, fr.roll_deg, fr.pitch_deg] for fr in want.frames]
            assert np.array_equal(demo["obs/pose"][()], np.float32(pose))
            depth = cv2.imdecode(np.frombuffer(want.frames[3].depth_png, np.uint8), -1)
            assert demo["obs/depth_mm"].dtype == np.uint16
            assert np.array_equal(demo["obs/depth_mm"][3], depth[..., None])
            bgr = cv2.imdecode(np.frombuffer(want.frames[3].color, np.uint8), cv2.IMREAD_COLOR)
            assert np.array_equal(demo["obs/rgb"][3], bgr[..., ::-1])
            total += n
        assert f["data"].attrs["total"] == total


def test_robomimic_sequence_dataset_loads_the_export(edited_db: str, tmp_path: Path) -> None:
    rm_dataset = pytest.importorskip(
        "robomimic.utils.dataset",
        reason="robomimic is not installed (`make install` puts it in the venv with "
        "`pip install --no-deps robomimic==0.3.0 termcolor==3.4.0`)",
    )
    import robomimic.utils.obs_utils as obs_utils

    path = _export(edited_db, tmp_path / "h5")
    obs_utils.initialize_obs_modality_mapping_from_dict(
        {"low_dim": ["depth_grid", "expert", "pose"], "rgb": ["rgb"], "depth": ["depth_mm"]}
    )
    for filter_key, n_demos in ((None, 3), ("train", 1)):
        ds = rm_dataset.SequenceDataset(
            hdf5_path=str(path),
            obs_keys=OBS_KEYS,
            dataset_keys=("actions", "rewards", "dones"),
            seq_length=10,
            hdf5_cache_mode="low_dim",
            filter_by_attribute=filter_key,
        )
        assert ds.n_demos == n_demos
        item = ds[0]
        assert item["actions"].shape == (10, 1) and item["obs"]["rgb"].shape == (10, 240, 320, 3)
        assert np.array_equal(item["actions"][:, 0], kept_frames(edited_db, 1).commands[:10])
