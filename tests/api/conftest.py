"""An app on a tiny world and a fresh database (SQLite or PostgreSQL), its lifespan running."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from rdlnav.api import create_app
from tests.clients import app_cfg
from tests.conftest import record_demos, write_world


@pytest.fixture
def client(tmp_path: Path, db_url: str) -> Iterator[TestClient]:
    """Every test using it runs twice: on a SQLite file and on PostgreSQL."""
    world = write_world(tmp_path)
    app = create_app(app_cfg(world=str(world), db=db_url, models_dir=tmp_path / "m"))
    with TestClient(app) as c:
        c.app_state = app.state  # type: ignore[attr-defined]
        yield c


@pytest.fixture
def lab(tmp_path: Path, db_url: str) -> Iterator[tuple[TestClient, str]]:
    """The app with record_demos' three episodes (ids 1 to 3), and its database URL."""
    world = write_world(tmp_path)
    record_demos(db_url, world)
    app = create_app(app_cfg(world=str(world), db=db_url, models_dir=tmp_path / "m"))
    with TestClient(app) as c:
        yield c, db_url


def wait_for(check: Callable[[], bool], timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.05)
    raise AssertionError("condition not met in time")
