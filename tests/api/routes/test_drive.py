"""Driving over HTTP through the real lifespan: simulation thread, viser, the database."""

from __future__ import annotations

import time
from pathlib import Path

from fastapi.testclient import TestClient
from sqlmodel import Session, func, select

from rdlnav.data import Frame
from rdlnav.sim import FAILURE_KEYS
from tests.api.conftest import wait_for
from tests.api.routes.fakes import save_autoencoder

_JSON = {"Content-Type": "application/json"}


def test_state(client: TestClient) -> None:
    s = client.get("/api/state").json()
    assert set(s["pose"]) == {"x", "y", "yaw"} and set(s["failures"]) == set(FAILURE_KEYS)
    assert s["driving"] is False and s["recording"] is None and s["command"] == 0


def test_expert_drive_records_frames_in_sqlite(client: TestClient) -> None:
    start = client.get("/api/state").json()
    r = client.post("/api/drive", json={"driver": "expert"})
    assert r.status_code == 200 and r.json()["driving"] and r.json()["driver"] == "expert"
    ep = client.post("/api/recording/start", json={"operator": "ada", "tags": ["demo"]}).json()
    time.sleep(2.2)
    stopped = client.post("/api/recording/stop").json()
    assert stopped["episode_id"] == ep["episode_id"] and 3 <= stopped["frames"] <= 8
    now = client.get("/api/state").json()
    assert now["t"] - start["t"] > 1.5, "the simulation runs in real time"
    assert now["real_time_factor"] > 0.8
    listed = client.get("/api/episodes").json()
    assert listed[0]["id"] == ep["episode_id"] and listed[0]["frames"] == stopped["frames"]
    assert listed[0]["status"] == "complete" and listed[0]["operator"] == "ada"
    with Session(client.app_state.engine) as db:  # type: ignore[attr-defined]
        n = db.exec(select(func.count()).where(Frame.episode_id == ep["episode_id"])).one()
    assert n == stopped["frames"]


def test_recording_start_without_body(client: TestClient) -> None:
    assert client.post("/api/recording/start").status_code == 200
    assert client.get("/api/state").json()["recording"] is not None
    assert client.post("/api/recording/start").status_code == 409


def test_bad_bodies_get_422_naming_the_field(client: TestClient) -> None:
    r = client.post("/api/drive", json={"driver": "autopilot"})
    assert r.status_code == 422 and "driver" in r.text and "autopilot" in r.text
    r = client.post("/api/drive", json={})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "driver"]
    r = client.post("/api/recording/start", json={"tags": "not-a-list"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "tags"]
    r = client.post("/api/control", json={"action": "fly"})
    assert r.status_code == 422 and "action" in r.text
    assert client.post("/api/recording/stop").status_code == 409
    # Python's JSON parser takes NaN and Infinity, JSON has no word for them: the 422 still
    # names the field, and the value it got as a string.
    for word in ("NaN", "Infinity", "-Infinity"):
        r = client.post("/api/drive", content=f'{{"driver": {word}}}', headers=_JSON)
        assert r.status_code == 422, r.text
        assert r.json()["detail"][0]["loc"] == ["body", "driver"]
        assert r.json()["detail"][0]["input"] == word
    r = client.post("/api/recording/start", content='{"tags": [1e999]}', headers=_JSON)
    assert r.status_code == 422 and r.json()["detail"][0]["input"] == "Infinity", r.text
    # and the loop is unharmed
    t0 = client.get("/api/state").json()["t"]
    client.post("/api/control", json={"action": "start"})
    wait_for(lambda: client.get("/api/state").json()["t"] > t0 + 0.3)


def _method_model(models_dir: Path, created_at: str, *, shipped: bool = False) -> str:
    """A registered model of the paper's method (untrained weights will do for the list)."""
    import torch

    from rdlnav.learning.kinds import METHOD
    from rdlnav.learning.registry import current_layout, save_model

    record = save_model(
        models_dir,
        kind=METHOD,
        tensors={"w": torch.zeros(1)},
        config={},
        layout=current_layout(),
        normalisation={},
        dataset={},
        created_at=created_at,
        shipped=shipped,
    )
    return record.id


def test_the_model_to_watch_is_the_newest_shipped_else_the_newest(
    client: TestClient, tmp_path: Path
) -> None:
    none = client.get("/api/drive/showcase").json()
    assert none["model"] is None and none["label"] == "RDL" and none["world"] == "test"
    assert "train one on the Train & models page" in none["missing"]
    models = tmp_path / "m"
    save_autoencoder(models, created_at="2026-03-01T00:00:00+00:00")  # newer, another kind
    old = _method_model(models, "2026-01-01T00:00:00+00:00")
    assert client.get("/api/drive/showcase").json()["model"]["id"] == old
    shipped = _method_model(models, "2026-01-02T00:00:00+00:00", shipped=True)
    _method_model(models, "2026-02-01T00:00:00+00:00")  # the newest, but not shipped
    pick = client.get("/api/drive/showcase").json()
    assert pick["model"] == {
        "id": shipped,
        "shipped": True,
        "created_at": "2026-01-02T00:00:00+00:00",
    }
    assert pick["missing"] is None


def test_a_driver_with_a_world_loads_it_first_and_a_bad_world_is_refused(
    client: TestClient,
) -> None:
    r = client.post("/api/drive", json={"driver": "expert", "world": "nowhere"})
    assert r.status_code == 422 and "world" in r.text and "nowhere" in r.text, r.text
    assert "test" in r.text, "the refusal lists the worlds there are"
    assert client.get("/api/state").json()["world"] == "tiny", "nothing changed"
    r = client.post("/api/drive", json={"driver": "model:missing", "world": "tiny"})
    assert r.status_code == 409 and "no model 'missing'" in r.text
    s = client.post("/api/drive", json={"driver": "expert", "world": "test"}).json()
    assert s["world"] == "test" and s["driver"] == "expert" and s["driving"]
