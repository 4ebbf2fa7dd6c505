"""Exports read back with pyarrow and h5py, frame by frame, with the effective labels."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pyarrow.parquet as pq
import pytest
from sqlmodel import Session

from rdlnav.cli import main
from rdlnav.data import make_engine
from rdlnav.data.labels import add_edit, effective
from tests.conftest import record_demos, write_world


@pytest.fixture
def db(tmp_path: Path, db_url: str) -> str:
    path = db_url
    record_demos(path, write_world(tmp_path))
    with Session(make_engine(path)) as s:
        add_edit(
            s,
            episode_id=1,
            kind="command",
            start=0,
            end=4,
            value={"command": -20.0},
            author="t",
            frames=40,
            commands=(-20.0, 0.0, 30.0),
        )
        add_edit(
            s,
            episode_id=1,
            kind="exclude",
            start=10,
            end=14,
            value={},
            author="t",
            frames=40,
            commands=(-20.0, 0.0, 30.0),
        )
    return path


def _expected(db: str, episode_id: int) -> np.ndarray:
    with Session(make_engine(db)) as s:
        labels = effective(s, episode_id)
    return labels.command[labels.included]


def test_lerobot_export_round_trip(db: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "lr"
    assert (
        main(
            [
                "export",
                "--format",
                "lerobot",
                "--db",
                str(db),
                "--episodes",
                "tag=demo",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["episodes"] == 2 and result["frames"] == 35 + 40
    table = pq.read_table(out / "data" / "chunk-000" / "episode_000000.parquet").to_pydict()
    assert np.allclose(table["action"], _expected(db, 1))
    assert table["source_frame_index"][:12] == [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 15, 16]
    assert len(table["observation.depth_grid"][0]) == 96
    assert (out / table["observation.images.rgb"][3]).read_bytes()[:2] == b"\xff\xd8"
    info = json.loads((out / "meta" / "info.json").read_text())
    assert info["total_frames"] == 75 and info["total_episodes"] == 2
    assert main(["export", "--format", "lerobot", "--db", str(db), "--out", str(out)]) == 2


def test_hdf5_export_round_trip(db: str, tmp_path: Path) -> None:
    out = tmp_path / "h5"
    assert (
        main(
            [
                "export",
                "--format",
                "hdf5",
                "--db",
                str(db),
                "--episodes",
                "tag=demo",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    with h5py.File(out / "dataset.hdf5") as f:
        demo = f["data/demo_0"]
        assert demo.attrs["num_samples"] == 35 and demo.attrs["source_episode_id"] == 1
        assert np.allclose(demo["actions"][:, 0], _expected(db, 1))
        assert demo["obs/rgb"].shape == (35, 240, 320, 3) and demo["obs/depth_grid"].shape == (
            35,
            96,
        )
        assert f["data/demo_1/actions"].shape == (40, 1) and f["data"].attrs["total"] == 75
