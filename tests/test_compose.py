"""docker-compose.yml against the Compose Specification, and what each profile runs.

No container engine runs here: the file is validated against the specification's JSON schema
(as Debian's docker-compose package ships it) and by `docker-compose config`, which resolves
profiles, anchors and variables the way `docker compose up` would.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import jsonschema
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
COMPOSE_SCHEMA = Path("/usr/lib/python3/dist-packages/compose/config/compose_spec.json")
SECRETS = {"RDLNAV_TOKEN": "t", "POSTGRES_PASSWORD": "p", "RAY_TOKEN": "r"}


def _compose() -> dict:
    return yaml.safe_load((ROOT / "docker-compose.yml").read_text())


def test_file_is_valid_against_the_compose_specification() -> None:
    import json

    if not COMPOSE_SCHEMA.is_file():
        pytest.fail(f"{COMPOSE_SCHEMA} missing: `make test` installs Debian's docker-compose")
    schema = json.loads(COMPOSE_SCHEMA.read_text())
    jsonschema.Draft7Validator(schema).validate(_compose())  # raises, naming the bad key
    exe = shutil.which("docker-compose")
    assert exe, "docker-compose is installed with the schema"
    r = subprocess.run(
        [exe, "-f", str(ROOT / "docker-compose.yml"), "--profile", "scale", "config", "-q"],
        capture_output=True,
        text=True,
        env=os.environ | SECRETS,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr


def test_default_is_the_app_alone_on_sqlite_with_volumes_and_health_check() -> None:
    services = _compose()["services"]
    default = [name for name, svc in services.items() if "profiles" not in svc]
    assert default == ["app"]
    app = services["app"]
    assert app["build"] == "." and (ROOT / "Dockerfile").is_file()
    assert "8000:8000" in app["ports"]
    assert "RDLNAV_DATABASE_URL" not in app["environment"], "SQLite in the datasets volume"
    mounts = {v.split(":")[1] for v in app["volumes"]}
    assert {"/app/datasets", "/app/models"} <= mounts
    assert "/api/health" in " ".join(app["healthcheck"]["test"])
    # It listens on all interfaces in its container, so it must be given the access token.
    assert app["environment"]["RDLNAV_TOKEN"].startswith("${RDLNAV_TOKEN:?")
    assert "Bearer" in " ".join(app["healthcheck"]["test"])
    dockerfile = (ROOT / "Dockerfile").read_text()
    assert "libegl1" in dockerfile and "libgl1-mesa-dri" in dockerfile
    assert "torch==2.13.0" in dockerfile and ".[scale]" in dockerfile
    # The evaluation page's reference lies where the settings look for it, under /app.
    from rdlnav.settings import PROJECT_ROOT, Settings

    reference = Settings().reference_dir.relative_to(PROJECT_ROOT).as_posix()
    assert f"COPY {reference} ./{reference}" in dockerfile


def test_scale_profile_runs_postgres_and_ray_and_an_app_using_them() -> None:
    compose = _compose()
    services = compose["services"]
    scale = {name for name, svc in services.items() if "scale" in svc.get("profiles", [])}
    assert scale == {"app-scale", "postgres", "ray-head", "ray-worker"}
    app = services["app-scale"]
    env = app["environment"]
    assert env["RDLNAV_DATABASE_URL"].startswith("postgresql+psycopg://rdlnav:")
    assert "@postgres:5432/rdlnav" in env["RDLNAV_DATABASE_URL"]
    assert env["RDLNAV_RAY_ADDRESS"] == "ray-head:6379"
    assert app["depends_on"] == {
        "postgres": {"condition": "service_healthy"},
        "ray-head": {"condition": "service_healthy"},
    }
    assert "pg_isready" in services["postgres"]["healthcheck"]["test"]
    assert "pgdata:/var/lib/postgresql/data" in services["postgres"]["volumes"]
    assert "pgdata" in compose["volumes"]
    assert "--head" in services["ray-head"]["command"]
    assert "--address=ray-head:6379" in services["ray-worker"]["command"]
    for name in ("app-scale", "ray-head", "ray-worker"):
        assert services[name]["environment"]["RAY_AUTH_TOKEN_PATH"] == "/run/ray/token"
        assert "./models:/app/models" in services[name]["volumes"], "jobs on Ray write models"
