"""The LeRobot v3.0 export read back with pyarrow, frame by frame, against the database's
effective labels (relabelled frames carry the new command, excluded frames are gone)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from sqlmodel import Session, select

from rdlnav.cli import main
from rdlnav.control import COMMANDS
from rdlnav.data import Episode, Frame, make_engine
from rdlnav.data.export import ExportError, export_episodes
from rdlnav.data.export.frames import check_episodes, read_episodes
from rdlnav.data.export.lerobot import write_lerobot
from rdlnav.data.labels import add_edit, effective
from tests.conftest import record_demos, write_world

EDITS = (  # (episode id, kind, start, end, value)
    (1, "command", 0, 4, {"command": -20.0}),
    (1, "exclude", 10, 14, {}),
    (2, "command", 20, 29, {"command": 30.0}),
    (2, "exclude", 0, 2, {}),
)
SPLITS = {1: "train", 2: "val", 3: "test"}


@pytest.fixture
def edited_db(tmp_path: Path, db_url: str) -> str:
    """Three recorded episodes of 40 frames, with relabels and exclusions, one per split."""
    record_demos(db_url, write_world(tmp_path))
    with Session(make_engine(db_url)) as s:
        for ep_id, kind, start, end, value in EDITS:
            add_edit(
                s,
                episode_id=ep_id,
                kind=kind,
                start=start,
                end=end,
                value=value,
                author="t",
                frames=40,
                commands=COMMANDS.values,
            )
        for ep_id, split in SPLITS.items():
            ep = s.get(Episode, ep_id)
            ep.split = split
            s.add(ep)
        s.commit()
    return db_url


@dataclass(frozen=True)
class Kept:
    """An episode's kept frames and their effective commands, straight from the database."""

    frames: list[Frame]
    commands: np.ndarray


def kept_frames(db: str, episode_id: int) -> Kept:
    with Session(make_engine(db)) as s:
        labels = effective(s, episode_id)
        keep = set(labels.index[labels.included].tolist())
        rows = s.exec(select(Frame).where(Frame.episode_id == episode_id).order_by(Frame.index))
        frames = [f for f in rows.all() if f.index in keep]
    return Kept(frames=frames, commands=labels.command[labels.included])


def _export(db: str, out: Path, *extra: str) -> dict:
    args = ["export", "--format", "lerobot", "--db", db, "--out", str(out), "--json", *extra]
    assert main(args) == 0
    return json.loads((out / "meta" / "info.json").read_text())


def test_lerobot_v30_layout_and_stats(edited_db: str, tmp_path: Path) -> None:
    out = tmp_path / "lr"
    info = _export(edited_db, out)
    assert info["codebase_version"] == "v3.0" and info["fps"] == 2.5
    assert info["total_episodes"] == 3 and info["total_tasks"] == 1
    assert info["total_frames"] == sum(len(kept_frames(edited_db, i).frames) for i in (1, 2, 3))
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] is None
    data = pq.read_table(out / info["data_path"].format(chunk_index=0, file_index=0))
    assert set(data.column_names) == set(info["features"])  # lerobot casts the file to them
    feats = info["features"]
    assert feats["observation.images.rgb"]["shape"] == [240, 320, 3]
    assert feats["observation.depth"]["shape"] == [240, 320, 1]
    assert str(data.schema.field("observation.state").type) == "fixed_size_list<element: float>[5]"
    assert str(data.schema.field("observation.images.rgb").type).startswith("struct<bytes: binary")
    hf = json.loads(data.schema.metadata[b"huggingface"])["info"]["features"]
    assert hf["observation.depth"] == {"_type": "Image"}
    tasks = pq.read_table(out / "meta" / "tasks.parquet")
    pandas_meta = json.loads(tasks.schema.metadata[b"pandas"])
    assert pandas_meta["index_columns"] == ["__index_level_0__"]
    assert tasks.column("task_index").to_pylist() == [0]
    assert tasks.column("__index_level_0__").to_pylist()[0].endswith("world tiny")


def test_lerobot_frames_match_the_database(edited_db: str, tmp_path: Path) -> None:
    with Session(make_engine(edited_db)) as s:
        for ep_id in (1, 2):  # the edits change labels and drop frames
            labels = effective(s, ep_id)
            assert np.any(labels.included & (labels.command != labels.recorded)), ep_id
            assert np.sum(~labels.included) > 0
    out = tmp_path / "lr"
    _export(edited_db, out)
    data = pq.read_table(out / "data" / "chunk-000" / "file-000.parquet").to_pydict()
    episodes = pq.read_table(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    rows = episodes.to_pylist()
    assert [r["source_episode_id"] for r in rows] == [1, 2, 3]
    assert [r["split"] for r in rows] == ["train", "val", "test"]
    start = 0
    for n, row in enumerate(rows):
        want = kept_frames(edited_db, row["source_episode_id"])
        count = len(want.frames)
        assert row["episode_index"] == n and row["length"] == count
        assert (row["dataset_from_index"], row["dataset_to_index"]) == (start, start + count)
        assert (row["data/chunk_index"], row["data/file_index"]) == (0, 0)
        part = {k: v[start : start + count] for k, v in data.items()}
        assert np.array_equal(np.float32(part["action"]), want.commands)
        assert part["source_frame_index"] == [f.index for f in want.frames]
        state = [[f.x, f.y, f.yaw_deg, f.roll_deg, f.pitch_deg] for f in want.frames]
        assert np.array_equal(np.float32(part["observation.state"]), np.float32(state))
        grid = [np.frombuffer(f.grid, "<f4") for f in want.frames]
        assert np.array_equal(np.float32(part["observation.depth_grid"]), np.stack(grid))
        assert [i["bytes"] for i in part["observation.depth"]] == [f.depth_png for f in want.frames]
        assert [i["bytes"] for i in part["observation.images.rgb"]] == [
            f.color for f in want.frames
        ]
        assert part["frame_index"] == list(range(count))
        assert part["index"] == list(range(start, start + count))
        assert np.allclose(part["timestamp"], np.arange(count) / 2.5)
        assert part["next.done"] == [False] * (count - 1) + [True]
        assert set(part["episode_index"]) == {n} and set(part["task_index"]) == {0}
        start += count
    assert start == len(data["index"])
    first = kept_frames(edited_db, 1)
    assert data["source_frame_index"][8:12] == [8, 9, 15, 16]  # 10..14 excluded
    assert data["action"][:5] == [-20.0] * 5 and first.commands[0] == -20.0

    stats = json.loads((out / "meta" / "stats.json").read_text())
    actions = np.concatenate([kept_frames(edited_db, i).commands for i in (1, 2, 3)])
    a = stats["action"]
    assert a["min"] == [actions.min()] and a["max"] == [actions.max()]
    assert a["count"] == [len(actions)]
    assert np.allclose(a["mean"], actions.mean()) and np.allclose(a["std"], actions.std())
    assert a["q01"] <= a["q10"] <= a["q50"] <= a["q90"] <= a["q99"]
    assert np.array(stats["observation.state"]["mean"]).shape == (5,)
    rgb = np.array(stats["observation.images.rgb"]["mean"])
    assert rgb.shape == (3, 1, 1) and 0 < rgb.min() and rgb.max() < 1
    depth = np.array(stats["observation.depth"]["max"])
    assert depth.shape == (1, 1, 1) and depth.max() > 255  # millimetres, not [0, 1]
    assert stats["next.done"]["max"] == [True] and stats["next.done"]["min"] == [False]
    row = pq.read_table(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()[0]
    assert row["stats/action/count"] == [row["length"]]


def test_lerobot_data_files_roll_over(edited_db: str, tmp_path: Path) -> None:
    engine = make_engine(edited_db)
    episodes = check_episodes(engine, [1, 2, 3])
    out = tmp_path / "lr"
    write_lerobot(read_episodes(engine, episodes), out, fps=2.5, file_mb=1)
    files = sorted(p.relative_to(out).as_posix() for p in (out / "data").rglob("*.parquet"))
    rows = pq.read_table(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    assert len(files) > 1
    assert files == sorted(
        {f"data/chunk-000/file-{r['data/file_index']:03d}.parquet" for r in rows}
    )
    index = []
    for r in rows:
        path = out / f"data/chunk-000/file-{r['data/file_index']:03d}.parquet"
        table = pq.read_table(path).to_pydict()
        index += [
            i
            for i, e in zip(table["index"], table["episode_index"], strict=True)
            if e == r["episode_index"]
        ]
    assert index == list(range(sum(r["length"] for r in rows)))


def test_export_refusals(edited_db: str, tmp_path: Path) -> None:
    engine = make_engine(edited_db)
    out = tmp_path / "lr"
    with pytest.raises(ExportError, match="no episode 99"):
        export_episodes(engine, episode_ids=[1, 99], fmt="lerobot", out=out)
    with pytest.raises(ExportError, match="selection is empty"):
        export_episodes(engine, episode_ids=[], fmt="lerobot", out=out)
    with Session(engine) as s:
        add_edit(
            s,
            episode_id=3,
            kind="exclude",
            start=0,
            end=39,
            value={},
            author="t",
            frames=40,
            commands=COMMANDS.values,
        )
        ep = s.get(Episode, 2)
        ep.control_period_s = 0.2
        s.add(ep)
        s.commit()
    for fmt in ("lerobot", "hdf5"):
        with pytest.raises(ExportError, match="every frame"):
            export_episodes(engine, episode_ids=[3], fmt=fmt, out=out)
        assert not out.exists()  # a failed export leaves nothing behind
    with pytest.raises(ExportError, match="different control periods"):
        export_episodes(engine, episode_ids=[1, 2], fmt="lerobot", out=out)
    assert (
        main(
            [
                "export",
                "--format",
                "lerobot",
                "--db",
                edited_db,
                "--out",
                str(out),
                "--episodes",
                "ids=3",
            ]
        )
        == 2
    )
    _export(edited_db, out, "--episodes", "ids=1")
    assert main(["export", "--format", "lerobot", "--db", edited_db, "--out", str(out)]) == 2


def test_lerobot_dataset_loads_the_export(edited_db: str, tmp_path: Path) -> None:
    lerobot_dataset = pytest.importorskip(
        "lerobot.datasets.lerobot_dataset",
        reason="lerobot is not installed here; `make check-lerobot` runs it in its own venv",
    )
    import torch

    out = tmp_path / "lr"
    _export(edited_db, out)
    ds = lerobot_dataset.LeRobotDataset("local/rdlnav", root=out)
    want = [kept_frames(edited_db, i) for i in (1, 2, 3)]
    assert len(ds) == sum(len(k.frames) for k in want) and ds.num_episodes == 3
    idx = 0
    for k in want:
        for f, command in zip(k.frames, k.commands, strict=True):
            item = ds[idx]
            assert float(item["action"]) == command
            assert int(item["source_frame_index"]) == f.index
            depth = (item["observation.depth"].to(torch.int32) & 0xFFFF).numpy()[0]
            assert item["observation.images.rgb"].shape == (3, 240, 320)
            assert depth.sum() == _depth(f).sum()
            idx += 1


def _depth(f: Frame) -> np.ndarray:
    import cv2

    return cv2.imdecode(np.frombuffer(f.depth_png, np.uint8), cv2.IMREAD_UNCHANGED).astype(int)


def test_export_reports_each_episode(
    edited_db: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    engine = make_engine(edited_db)
    seen: list[tuple[int, int]] = []
    result = export_episodes(
        engine,
        episode_ids=[1, 2, 3],
        fmt="hdf5",
        out=tmp_path / "h5",
        on_episode=lambda done, total: seen.append((done, total)),
    )
    assert result.episodes == 3
    assert seen == [(1, 3), (2, 3), (3, 3)]
    capsys.readouterr()
    _export(edited_db, tmp_path / "lr")
    err = capsys.readouterr().err
    assert "export: 3/3 episodes (100%)" in err, err  # without a terminal: plain lines
