"""The labeler's API: non-destructive edits, undo and redo, effective labels, bulk actions."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from sqlmodel import Session

from rdlnav.api import AppCfg, create_app
from rdlnav.data import make_engine
from rdlnav.learning import effective_labels, load_episodes, parse_selector
from tests.conftest import record_demos, write_world


@pytest.fixture
def lab(tmp_path: Path, db_url: str) -> Iterator[tuple[TestClient, str]]:
    world = write_world(tmp_path)
    record_demos(db_url, world)
    app = create_app(AppCfg(world=str(world), db=db_url, models_dir=tmp_path / "m"))
    with TestClient(app) as c:
        yield c, db_url


def test_relabel_exclude_undo_redo_and_training_sees_it(lab: tuple[TestClient, str]) -> None:
    client, db = lab
    before = client.get("/api/episodes/1/tracks").json()
    assert before["command"] == before["recorded"] and all(before["included"])
    r = client.post(
        "/api/episodes/1/edits",
        json={"kind": "command", "start": 5, "end": 9, "command": 30, "author": "ana"},
    )
    assert r.status_code == 201 and r.json()["author"] == "ana"
    client.post("/api/episodes/1/edits", json={"kind": "exclude", "start": 20, "end": 24})
    client.post(
        "/api/episodes/1/edits", json={"kind": "tag", "start": 5, "end": 9, "tag": "late turn"}
    )
    t = client.get("/api/episodes/1/tracks").json()
    assert t["command"][5:10] == [30.0] * 5 and t["recorded"] == before["recorded"]
    assert not any(t["included"][20:25]) and sum(t["included"]) == 35
    assert t["segment_tags"][0]["tag"] == "late turn"
    with Session(make_engine(db)) as s:
        index, commands, included = effective_labels(s, 1)
    assert list(commands[5:10]) == [30.0] * 5 and included.sum() == 35
    ep = next(e for e in load_episodes(make_engine(db), parse_selector("ids=1")))
    assert len(ep) == 35 and 20 not in ep.frame_index
    assert client.post("/api/episodes/1/undo").json()["kind"] == "tag"
    assert client.post("/api/episodes/1/undo").json()["kind"] == "exclude"
    assert all(client.get("/api/episodes/1/tracks").json()["included"])
    assert client.post("/api/episodes/1/redo").json()["kind"] == "exclude"
    assert sum(client.get("/api/episodes/1/tracks").json()["included"]) == 35
    client.post("/api/episodes/1/edits", json={"kind": "trim", "start": 2, "end": 37})
    assert client.post("/api/episodes/1/redo").status_code == 409, "a new edit drops the redo"
    t = client.get("/api/episodes/1/tracks").json()
    assert sum(t["included"]) == 36 - 5 and not t["included"][0] and not t["included"][39]
    edits = client.get("/api/episodes/1/edits").json()
    assert [e["kind"] for e in edits] == ["command", "exclude", "tag", "trim"]
    assert [e["dropped"] for e in edits] == [False, False, True, False]


def test_bad_edits_name_the_field(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    r = client.post(
        "/api/episodes/1/edits", json={"kind": "command", "start": 0, "end": 99, "command": 30}
    )
    assert r.status_code == 422 and "start, end" in r.text
    r = client.post(
        "/api/episodes/1/edits", json={"kind": "command", "start": 0, "end": 3, "command": 12}
    )
    assert r.status_code == 422 and "value.command" in r.text
    assert (
        client.post(
            "/api/episodes/9/edits", json={"kind": "exclude", "start": 0, "end": 1}
        ).status_code
        == 404
    )
    assert client.post("/api/episodes/1/undo").status_code == 409


def test_table_bulk_tag_split_and_soft_delete(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    rows = client.get("/api/episodes/table").json()
    assert [r["id"] for r in rows] == [3, 2, 1]
    assert sum(rows[0]["commands"].values()) == 40 and set(rows[0]["failures"]) >= {"falling"}
    client.post("/api/episodes/bulk", json={"ids": [1, 2], "action": "split", "value": "val"})
    client.post("/api/episodes/bulk", json={"ids": [1], "action": "tag", "value": "clean"})
    client.post("/api/episodes/bulk", json={"ids": [3], "action": "delete"})
    assert [r["id"] for r in client.get("/api/episodes/table?split=val").json()] == [2, 1]
    assert [r["id"] for r in client.get("/api/episodes/table?tag=clean").json()] == [1]
    assert [r["id"] for r in client.get("/api/episodes/table?deleted=true").json()] == [3]
    assert 3 not in [e["id"] for e in client.get("/api/episodes").json()]
    client.post("/api/episodes/bulk", json={"ids": [3], "action": "restore"})
    assert 3 in [e["id"] for e in client.get("/api/episodes").json()]
    r = client.post("/api/episodes/bulk", json={"ids": [1], "action": "split", "value": "x"})
    assert r.status_code == 422


def test_frame_images(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    rgb = client.get("/api/episodes/1/frames/3/rgb.jpg")
    assert rgb.status_code == 200 and rgb.content[:2] == b"\xff\xd8"
    depth = client.get("/api/episodes/1/frames/3/depth.png")
    assert depth.content[:4] == b"\x89PNG"
    assert client.get("/api/episodes/1/frames/999/rgb.jpg").status_code == 404
    arr = np.frombuffer(client.get("/api/episodes/1/frames/3/depth.jpg").content, np.uint8)
    assert arr.size > 1000


def test_training_reports_the_edited_labels(lab: tuple[TestClient, str], tmp_path: Path) -> None:
    from rdlnav.learning import AutoencoderCfg, TrainCfg, train

    client, db = lab
    client.post(
        "/api/episodes/1/edits", json={"kind": "command", "start": 0, "end": 9, "command": -20}
    )
    client.post("/api/episodes/1/edits", json={"kind": "exclude", "start": 30, "end": 39})
    rec = train(
        TrainCfg(controller="sdl", episodes="tag=demo", autoencoder=AutoencoderCfg(epochs=2)),
        engine=make_engine(db),
        models_dir=tmp_path / "m2",
    )
    m = rec.metrics
    assert m["excluded_frames"] == 10 and m["train_frames"] + m["val_frames"] == 70
    recorded = client.get("/api/episodes/1/tracks").json()["recorded"][:10]
    assert m["relabelled_frames"] == sum(1 for c in recorded if c != -20)


def test_grid_and_reconstruction(lab: tuple[TestClient, str], tmp_path: Path) -> None:
    from rdlnav.learning import AutoencoderCfg, TrainCfg, train

    client, db = lab
    g = client.get("/api/episodes/1/grid/0").json()
    assert len(g["grid"]) == 96 and g["reconstruction"] is None
    assert len(g["guide_cells"]) == 6 and len(g["guide_cells"][0]) == 8
    train(
        TrainCfg(controller="sdl", autoencoder=AutoencoderCfg(epochs=2)),
        engine=make_engine(db),
        models_dir=tmp_path / "m",
    )
    g = client.get("/api/episodes/1/grid/0").json()
    assert len(g["reconstruction"]) == 96 and g["autoencoder"].startswith("autoencoder-")


def test_replay_moves_the_robot_along_the_recorded_poses(lab: tuple[TestClient, str]) -> None:
    import time

    client, _ = lab
    tracks = client.get("/api/episodes/1/tracks").json()
    r = client.post("/api/episodes/1/replay")
    assert r.status_code == 200 and r.json()["frames"] == 40
    time.sleep(1.0)
    s = client.get("/api/state").json()
    assert not s["driving"]
    dist = [
        ((x - s["pose"]["x"]) ** 2 + (y - s["pose"]["y"]) ** 2) ** 0.5
        for x, y in zip(tracks["x"], tracks["y"], strict=True)
    ]
    nearest = dist.index(min(dist))
    assert min(dist) < 0.1 and 1 <= nearest <= 5, "about 2.5 recorded frames a second"
