"""Training jobs through the API: a worker process trains; cancel and a crash are handled."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from rdlnav.api import AppCfg, create_app
from rdlnav.control import ExpertCfg, ExpertController, RandomWalkController, rollout
from rdlnav.data import Recorder, make_engine
from rdlnav.sim import Simulation
from rdlnav.world import load_world
from tests.conftest import write_world


def _record(db: Path, world_path: Path) -> None:
    world = load_world(world_path)
    sim, rec = Simulation(world), Recorder(make_engine(db))
    for i, ctl in enumerate(
        [
            ExpertController(world, ExpertCfg(noise=0.5), seed=1),
            ExpertController(world, ExpertCfg(noise=0.5), seed=2),
            RandomWalkController(seed=3),
        ]
    ):
        rec.start(
            world="tiny",
            driver=ctl.name,
            control_period_s=0.4,
            tags=["demo"] if i < 2 else ["random"],
        )
        rollout(sim, ctl, steps=40, start=i % 2, on_step=rec.add)
        rec.stop()
    sim.close()


@pytest.fixture
def app_client(tmp_path: Path) -> Iterator[TestClient]:
    world = write_world(tmp_path)
    _record(tmp_path / "j.db", world)
    app = create_app(AppCfg(world=str(world), db=tmp_path / "j.db", models_dir=tmp_path / "m"))
    with TestClient(app) as c:
        yield c


def _wait_job(client: TestClient, job_id: int, statuses: set[str], timeout: float = 90) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = client.get(f"/api/jobs/{job_id}").json()
        if job["status"] in statuses:
            return job
        time.sleep(0.3)
    raise AssertionError(f"job {job_id} stayed {job['status']}")


def test_train_job_end_to_end_then_drive_the_model(app_client: TestClient) -> None:
    r = app_client.post(
        "/api/jobs",
        json={"controller": "rdl", "episodes": "tag=demo", "epochs": 20, "autoencoder_epochs": 10},
    )
    assert r.status_code == 201
    job = _wait_job(app_client, r.json()["id"], {"succeeded", "failed"})
    assert job["status"] == "succeeded", job["error"]
    assert job["progress"] == 1.0 and job["metrics"]["train_frames"] > 0
    model_id = job["result"]["model_id"]
    with app_client.stream("GET", f"/api/jobs/{job['id']}/events") as events:
        body = "".join(events.iter_text())
    assert "event: progress" in body and '"phase": "autoencoder"' in body
    assert '"phase": "controller"' in body and '"status": "succeeded"' in body
    kinds = {m["kind"] for m in app_client.get("/api/models").json()}
    assert kinds == {"autoencoder", "rdl"}
    r = app_client.post("/api/drive", json={"driver": f"model:{model_id}"})
    assert r.status_code == 200, r.text
    s = r.json()
    assert s["driver"] == f"model:{model_id}" and s["driving"]
    t0 = s["t"]
    time.sleep(1.0)
    assert app_client.get("/api/state").json()["t"] > t0 + 0.5


def test_cancel_and_crashed_worker(app_client: TestClient) -> None:
    slow = {"controller": "mlp-lstm", "episodes": "tag=demo", "epochs": 100_000}
    a = app_client.post("/api/jobs", json=slow).json()
    b = app_client.post("/api/jobs", json=slow).json()
    _wait_job(app_client, a["id"], {"running"})
    job_b = _wait_job(app_client, b["id"], {"running"})
    while app_client.get(f"/api/jobs/{a['id']}").json()["phase"] != "controller":
        time.sleep(0.3)
    assert app_client.post(f"/api/jobs/{a['id']}/cancel").status_code == 200
    assert _wait_job(app_client, a["id"], {"cancelled", "failed"})["status"] == "cancelled"
    os.kill(job_b["pid"], signal.SIGKILL)
    crashed = _wait_job(app_client, b["id"], {"failed", "cancelled"})
    assert crashed["status"] == "failed" and "SIGKILL" in crashed["error"]
    assert app_client.get("/api/health").json()["simulation"] is True
    assert app_client.post(f"/api/jobs/{a['id']}/cancel").status_code == 409


def test_bad_job_requests_are_refused(app_client: TestClient) -> None:
    r = app_client.post("/api/jobs", json={"controller": "transformer"})
    assert r.status_code == 422 and "controller" in r.text
    r = app_client.post("/api/jobs", json={"episodes": "colour=blue"})
    assert r.status_code == 422 and "episodes" in r.text
    r = app_client.post("/api/drive", json={"driver": "model:nope"})
    assert r.status_code == 409 and "no model" in r.text
