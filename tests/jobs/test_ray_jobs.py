"""With RDLNAV_RAY_ADDRESS, a training job is a task on the Ray cluster (a real local head),
with its database on SQLite or on PostgreSQL."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from rdlnav.api import create_app
from rdlnav.settings import get_settings
from tests.clients import app_cfg
from tests.conftest import record_demos, wait_job, write_world

# One test process owns the Ray head (its teardown stops every Ray process of the user).
pytestmark = pytest.mark.xdist_group("ray")


@pytest.fixture
def ray_client(
    ray_head: str, tmp_path: Path, db_url: str, monkeypatch: pytest.MonkeyPatch
) -> Iterator[TestClient]:
    """The app on recorded demonstrations, its jobs sent to the Ray head."""
    world = write_world(tmp_path)
    record_demos(db_url, world)
    monkeypatch.setenv("RDLNAV_RAY_ADDRESS", ray_head)
    get_settings.cache_clear()
    try:
        app = create_app(app_cfg(world=str(world), db=db_url, models_dir=tmp_path / "m"))
        with TestClient(app) as client:
            yield client
    finally:
        monkeypatch.delenv("RDLNAV_RAY_ADDRESS")
        get_settings.cache_clear()


def test_training_job_runs_as_a_ray_task(ray_client: TestClient, tmp_path: Path) -> None:
    r = ray_client.post(
        "/api/jobs", json={"controller": "sdl", "episodes": "tag=demo", "autoencoder_epochs": 5}
    )
    assert r.status_code == 201, r.text
    job = wait_job(ray_client, r.json()["id"], {"succeeded", "failed"}, timeout=240)
    assert ray_client.get("/api/health").json()["simulation"] is True
    assert job["status"] == "succeeded", job["error"]
    assert job["pid"] not in (None, os.getpid()), "it ran in a Ray worker, not in the server"
    model = tmp_path / "m" / job["result"]["model_id"]
    assert (model / "model.safetensors").is_file() and (model / "model.json").is_file()


def test_ray_job_cancelled_and_crashed(ray_client: TestClient) -> None:
    client = ray_client
    slow = {"controller": "mlp-lstm", "episodes": "tag=demo", "epochs": 100_000}
    a = client.post("/api/jobs", json=slow).json()
    wait_job(client, a["id"], {"running"}, timeout=120)
    while client.get(f"/api/jobs/{a['id']}").json()["phase"] != "controller":
        time.sleep(0.3)
    client.post(f"/api/jobs/{a['id']}/cancel")
    cancelled = wait_job(client, a["id"], {"cancelled", "failed"}, timeout=60)
    b = client.post("/api/jobs", json=slow).json()
    running = wait_job(client, b["id"], {"running"}, timeout=120)
    os.kill(running["pid"], signal.SIGKILL)  # the Ray worker process dies
    crashed = wait_job(client, b["id"], {"failed", "cancelled", "succeeded"}, timeout=60)
    assert client.get("/api/health").json()["simulation"] is True
    assert cancelled["status"] == "cancelled"
    assert crashed["status"] == "failed" and "the Ray task ended" in crashed["error"]
