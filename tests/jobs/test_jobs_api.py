"""Training jobs through the API: a worker process trains; cancel and a crash are handled."""

from __future__ import annotations

import os
import signal
import time

from fastapi.testclient import TestClient

from tests.conftest import wait_job


def test_train_job_end_to_end_then_drive_the_model(app_client: TestClient) -> None:
    r = app_client.post(
        "/api/jobs",
        json={"controller": "rdl", "episodes": "tag=demo", "epochs": 20, "autoencoder_epochs": 10},
    )
    assert r.status_code == 201
    job = wait_job(app_client, r.json()["id"], {"succeeded", "failed"})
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
    wait_job(app_client, a["id"], {"running"})
    job_b = wait_job(app_client, b["id"], {"running"})
    while app_client.get(f"/api/jobs/{a['id']}").json()["phase"] != "controller":
        time.sleep(0.3)
    assert app_client.post(f"/api/jobs/{a['id']}/cancel").status_code == 200
    assert wait_job(app_client, a["id"], {"cancelled", "failed"})["status"] == "cancelled"
    os.kill(job_b["pid"], signal.SIGKILL)
    crashed = wait_job(app_client, b["id"], {"failed", "cancelled"})
    assert crashed["status"] == "failed" and "SIGKILL" in crashed["error"]
    assert app_client.get("/api/health").json()["simulation"] is True
    assert app_client.post(f"/api/jobs/{a['id']}/cancel").status_code == 409


def test_bad_job_requests_are_refused(app_client: TestClient) -> None:
    r = app_client.post("/api/jobs", json={"controller": "transformer"})
    assert r.status_code == 422 and "controller" in r.text
    r = app_client.post("/api/jobs", json={"episodes": "colour=blue"})
    assert r.status_code == 422 and "episodes" in r.text
    r = app_client.post("/api/jobs", json={"episodes": "ids=1-99999999999999999999"})
    assert r.status_code == 422 and r.json()["detail"].startswith("episodes: "), r.text
    r = app_client.post(
        "/api/jobs", content='{"seed": NaN}', headers={"Content-Type": "application/json"}
    )
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "seed", r.text
    r = app_client.post("/api/drive", json={"driver": "model:nope"})
    assert r.status_code == 409 and "no model" in r.text
