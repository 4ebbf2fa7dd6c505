"""docker-compose.yml: one app service with the data volumes and a health check."""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def test_compose_file_runs_the_app_with_volumes_and_health_check() -> None:
    compose = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    app = compose["services"]["app"]
    assert app["build"] == "." and (ROOT / "Dockerfile").is_file()
    assert "8000:8000" in app["ports"]
    mounts = {v.split(":")[1] for v in app["volumes"]}
    assert {"/app/datasets", "/app/models"} <= mounts
    assert "/api/health" in " ".join(app["healthcheck"]["test"])
    # It listens on all interfaces in its container, so it must be given the access token.
    assert app["environment"]["RDLNAV_TOKEN"].startswith("${RDLNAV_TOKEN:?")
    assert "Bearer" in " ".join(app["healthcheck"]["test"])
    dockerfile = (ROOT / "Dockerfile").read_text()
    assert "libegl1" in dockerfile and "libgl1-mesa-dri" in dockerfile
    assert "torch==2.13.0" in dockerfile
