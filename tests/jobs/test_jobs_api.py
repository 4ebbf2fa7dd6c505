"""Jobs through the API: a worker process trains or collects; cancel and a crash are handled;
the data check before a training job."""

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


def test_collect_job_then_check_the_data_it_recorded(app_client: TestClient) -> None:
    r = app_client.post(
        "/api/jobs",
        json={"kind": "collect", "frames": 24, "episode_frames": 10, "world": "tiny", "tag": "c"},
    )
    assert r.status_code == 201, r.text
    job = wait_job(app_client, r.json()["id"], {"succeeded", "failed", "cancelled"})
    assert job["status"] == "succeeded", job["error"]
    assert [e["frames"] for e in job["result"]["episodes"]] == [10, 10, 4]
    assert job["params"]["noise"] == 0.5 and job["params"]["label"] == "clean"
    selector = job["result"]["selector"]
    assert selector == "world=tiny,tag=c"
    check = app_client.get("/api/training/check", params={"episodes": selector}).json()
    assert check["train_episodes"] + check["val_episodes"] == 3
    assert check["train_frames"] + check["val_frames"] == 24
    assert "few_frames" in [w["code"] for w in check["warnings"]]
    assert app_client.get("/api/collect/defaults").json()["frames"] == 5640


def test_the_data_check_before_a_training_job(app_client: TestClient) -> None:
    r = app_client.get("/api/training/check", params={"episodes": "tag=demo"})
    assert r.status_code == 200, r.text
    check = r.json()
    assert (check["train_episodes"], check["val_episodes"], check["train_frames"]) == (1, 1, 40)
    codes = [w["code"] for w in check["warnings"]]
    assert codes[:3] == ["few_frames", "few_episodes", "few_validation"], codes
    assert all(w["advice"] for w in check["warnings"])
    none = app_client.get("/api/training/check", params={"episodes": "tag=nope"}).json()
    assert [w["code"] for w in none["warnings"]] == ["no_episodes"]
    r = app_client.get("/api/training/check", params={"episodes": "colour=blue"})
    assert r.status_code == 422 and r.json()["detail"].startswith("episodes: ")
    r = app_client.get("/api/training/check", params={"controller": "transformer"})
    assert r.status_code == 422 and "controller" in r.text


def test_bad_collect_requests_are_refused(app_client: TestClient) -> None:
    for body, name in [
        ({"noise": 1.5}, "noise"),
        ({"frames": 0}, "frames"),
        ({"label": "noisy"}, "label"),
        ({"colour": "blue"}, "colour"),
        ({"tag": "x" * 65}, "tag"),
    ]:
        r = app_client.post("/api/jobs", json={"kind": "collect"} | body)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == name, r.text
    r = app_client.post("/api/jobs", json={"kind": "collect", "world": "mars"})
    assert r.status_code == 422 and r.json()["detail"].startswith("world: no world named")
    assert app_client.get("/api/jobs").json() == []


def test_a_job_on_no_episodes_fails_in_the_pages_words(app_client: TestClient) -> None:
    r = app_client.post("/api/jobs", json={"controller": "mlp", "episodes": "tag=nope"})
    job = wait_job(app_client, r.json()["id"], {"failed", "succeeded"})
    assert job["status"] == "failed"
    assert "collect demonstrations with the expert on the training page" in job["error"]
    assert "drive page" in job["error"] and "rdlnav" not in job["error"]
    assert "--" not in job["error"]
