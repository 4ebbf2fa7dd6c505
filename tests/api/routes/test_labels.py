"""Label edits over HTTP: non-destructive edits, undo and redo, and training sees them."""

from __future__ import annotations

from pathlib import Path

from fastapi.testclient import TestClient
from sqlmodel import Session

from rdlnav.data import make_engine
from rdlnav.learning import effective_labels, load_episodes, parse_selector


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
    assert edits[0]["value"] == {"command": 30.0} and edits[0]["undone"] is False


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
