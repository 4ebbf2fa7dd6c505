"""With RDLNAV_RAY_ADDRESS, a training job is a task on the Ray cluster (a real local head),
with its database on SQLite or on PostgreSQL."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from rdlnav.api import AppCfg, create_app
from rdlnav.settings import get_settings
from tests.conftest import record_demos, wait_job, write_world


def test_training_job_runs_as_a_ray_task(
    ray_head: str, tmp_path: Path, db_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    world, db = write_world(tmp_path), db_url
    record_demos(db, world)
    monkeypatch.setenv("RDLNAV_RAY_ADDRESS", ray_head)
    get_settings.cache_clear()
    try:
        app = create_app(AppCfg(world=str(world), db=db, models_dir=tmp_path / "m"))
        with TestClient(app) as client:
            r = client.post(
                "/api/jobs",
                json={"controller": "sdl", "episodes": "tag=demo", "autoencoder_epochs": 5},
            )
            assert r.status_code == 201, r.text
            job = wait_job(client, r.json()["id"], {"succeeded", "failed"}, timeout=240)
            assert client.get("/api/health").json()["simulation"] is True
    finally:
        monkeypatch.delenv("RDLNAV_RAY_ADDRESS")
        get_settings.cache_clear()
    assert job["status"] == "succeeded", job["error"]
    assert job["pid"] not in (None, os.getpid()), "it ran in a Ray worker, not in the server"
    model = tmp_path / "m" / job["result"]["model_id"]
    assert (model / "model.safetensors").is_file() and (model / "model.json").is_file()


def test_ray_job_cancelled_and_crashed(
    ray_head: str, tmp_path: Path, db_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    import signal
    import time

    world, db = write_world(tmp_path), db_url
    record_demos(db, world)
    monkeypatch.setenv("RDLNAV_RAY_ADDRESS", ray_head)
    get_settings.cache_clear()
    slow = {"controller": "mlp-lstm", "episodes": "tag=demo", "epochs": 100_000}
    try:
        app = create_app(AppCfg(world=str(world), db=db, models_dir=tmp_path / "m"))
        with TestClient(app) as client:
            a = client.post("/api/jobs", json=slow).json()
            running = wait_job(client, a["id"], {"running"}, timeout=120)
            while client.get(f"/api/jobs/{a['id']}").json()["phase"] != "controller":
                time.sleep(0.3)
            client.post(f"/api/jobs/{a['id']}/cancel")
            cancelled = wait_job(client, a["id"], {"cancelled", "failed"}, timeout=60)
            b = client.post("/api/jobs", json=slow).json()
            running = wait_job(client, b["id"], {"running"}, timeout=120)
            os.kill(running["pid"], signal.SIGKILL)  # the Ray worker process dies
            crashed = wait_job(client, b["id"], {"failed", "cancelled", "succeeded"}, timeout=60)
            alive = client.get("/api/health").json()["simulation"]
    finally:
        monkeypatch.delenv("RDLNAV_RAY_ADDRESS")
        get_settings.cache_clear()
    assert cancelled["status"] == "cancelled"
    assert crashed["status"] == "failed" and "the Ray task ended" in crashed["error"]
    assert alive is True
