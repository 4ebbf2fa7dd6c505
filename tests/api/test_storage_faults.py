"""A full or read-only disk while the app runs, on SQLite and on PostgreSQL: the recording stops
with a clear error in the page and the log, committed frames stay, writes get 507, reads and the
simulation go on, and once the disk takes writes again so does the app, without a restart.

The full disk is real: the database lives on a small tmpfs filled with a ballast file (for
PostgreSQL, a tablespace on that tmpfs), so the kernel answers ENOSPC. A read-only disk cannot be
made under an open database (Linux refuses to remount a filesystem read-only while files on it
are open for writing), so read-only is each engine's own refusal: SQLite connections with
`query_only` (it answers "attempt to write a readonly database", as for an unwritable file) and
a PostgreSQL database whose transactions are read-only (as on a standby after a failover).
"""

from __future__ import annotations

import contextlib
import os
import pwd
import shutil
import subprocess
import tempfile
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import psycopg
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import Engine, event, text

from rdlnav.api import create_app
from tests.api.conftest import wait_for
from tests.clients import app_cfg
from tests.conftest import write_world


@dataclass(kw_only=True)
class Storage:
    """A database on a small filesystem of its own, with switches for the faults."""

    engine_kind: str
    url: str
    disk: Path
    admin: str | None = None  # PostgreSQL: a superuser URL to the server
    name: str | None = None  # PostgreSQL: the database
    _ballast: Path | None = None
    _query_only: list = field(default_factory=list)

    def fill(self) -> None:
        """Leave no room on the disk: a ballast file takes all that is free."""
        self._ballast = self.disk / "ballast"
        with open(self._ballast, "wb", buffering=0) as f:
            for block in (b"\0" * 65536, b"\0" * 512):  # big blocks, then the crumbs
                with contextlib.suppress(OSError):
                    while True:
                        f.write(block)

    def free(self) -> None:
        if self._ballast is not None:
            self._ballast.unlink()
            self._ballast = None

    def read_only(self, engine: Engine) -> None:
        if self.engine_kind == "sqlite":

            def _ro(dbapi_conn, _record) -> None:  # noqa: ANN001
                dbapi_conn.execute("pragma query_only = on")

            event.listen(engine, "connect", _ro)
            self._query_only.append(_ro)
            engine.dispose()  # the pooled connections go; new ones are read-only
        else:
            self._pg(f"alter database {self.name} set default_transaction_read_only = on")
            self._drop_connections()

    def writable(self, engine: Engine) -> None:
        if self.engine_kind == "sqlite":
            for fn in self._query_only:
                event.remove(engine, "connect", fn)
            self._query_only.clear()
            engine.dispose()
        else:
            self._pg(f"alter database {self.name} set default_transaction_read_only = off")
            self._drop_connections()

    def _drop_connections(self) -> None:
        """What a failover does: the server ends every session; the app reconnects."""
        self._pg(
            "select pg_terminate_backend(pid) from pg_stat_activity "
            f"where datname = '{self.name}' and pid <> pg_backend_pid()"
        )

    def _pg(self, sql: str) -> None:
        assert self.admin is not None
        with psycopg.connect(self.admin + "/postgres", autocommit=True) as c:
            c.execute(sql)


@pytest.fixture(params=["sqlite", "postgresql"])
def storage(request: pytest.FixtureRequest) -> Iterator[Storage]:
    # Outside pytest's private temporary folder: the PostgreSQL server's user must reach it.
    disk = Path(tempfile.mkdtemp(prefix="rdlnav-disk-"))
    disk.chmod(0o755)
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(disk)], capture_output=True
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small filesystem here: {mounted.stderr.decode().strip()}")
    try:
        if request.param == "sqlite":
            yield Storage(engine_kind="sqlite", url=str(disk / "small.db"), disk=disk)
            return
        base = request.getfixturevalue("postgres")
        admin = base.replace("+psycopg", "")
        space, name = disk / "pg", f"t_{uuid.uuid4().hex[:16]}"
        space.mkdir()
        if os.geteuid() == 0:
            pg = pwd.getpwnam("postgres")
            os.chown(space, pg.pw_uid, pg.pw_gid)
        with psycopg.connect(admin + "/postgres", autocommit=True) as c:
            c.execute(f"create tablespace {name} location '{space}'")
            c.execute(f"create database {name} tablespace {name}")
        try:
            yield Storage(
                engine_kind="postgresql", url=f"{base}/{name}", disk=disk, admin=admin, name=name
            )
        finally:
            with psycopg.connect(admin + "/postgres", autocommit=True) as c:
                c.execute(f"drop database if exists {name} with (force)")
                c.execute(f"drop tablespace if exists {name}")
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)
        shutil.rmtree(disk, ignore_errors=True)


@pytest.fixture
def app(tmp_path: Path, storage: Storage) -> Iterator[tuple[TestClient, Engine]]:
    world = write_world(tmp_path)
    application = create_app(app_cfg(world=str(world), db=storage.url, models_dir=tmp_path / "m"))
    with TestClient(application) as client:
        client.post("/api/drive", json={"driver": "expert"})
        yield client, application.state.engine


def _frames(engine: Engine, episode: int) -> tuple[str, list[int]]:
    with engine.connect() as c:
        status = c.execute(text("select status from episode where id = :e"), {"e": episode})
        idx = c.execute(
            text('select "index" from frame where episode_id = :e order by 1'), {"e": episode}
        )
        return status.scalar_one(), [r[0] for r in idx]


def _simulation_goes_on(client: TestClient) -> None:
    t0 = client.get("/api/state").json()["t"]
    time.sleep(1.0)
    after = client.get("/api/state").json()
    assert after["t"] > t0 + 0.5 and after["driving"], "the simulation goes on"
    assert client.get("/api/health").json()["simulation"]


def test_a_full_disk_stops_the_recording_not_the_simulation(
    app: tuple[TestClient, Engine], storage: Storage
) -> None:
    client, engine = app
    episode = client.post("/api/recording/start").json()["episode_id"]
    wait_for(lambda: _frames(engine, episode)[1] != [], timeout=10)  # frames committed
    storage.fill()
    wait_for(lambda: client.get("/api/state").json()["recording"] is None, timeout=30)
    error = client.get("/api/state").json()["error"]
    assert f"recording of episode {episode} stopped" in error and "refused a write" in error
    _simulation_goes_on(client)
    # With the disk full a new episode may still fit where the last one did (PostgreSQL has
    # room left in the episode table's page) or may not (SQLite): either way it is refused, at
    # once or at its first frames, and nothing crashes.
    retry = client.post("/api/recording/start")
    assert retry.status_code in (200, 507), retry.text
    if retry.status_code == 507:
        assert "refused a write" in retry.json()["detail"]
    else:
        wait_for(lambda: client.get("/api/state").json()["recording"] is None, timeout=30)
    assert client.get("/api/episodes").status_code == 200, "reading goes on"

    storage.free()
    again = client.post("/api/recording/start")
    assert again.status_code == 200, again.text
    fresh = again.json()["episode_id"]
    wait_for(lambda: len(_frames(engine, fresh)[1]) >= 2, timeout=10)
    assert client.post("/api/recording/stop").status_code == 200
    assert _frames(engine, fresh)[0] == "complete", "with room again, recording works"
    status, idx = _frames(engine, episode)
    assert status == "interrupted", "closed as interrupted, if need be once the disk had room"
    assert len(idx) >= 1 and idx == list(range(len(idx))), "the committed frames are kept"


def test_a_read_only_database_refuses_writes_with_a_clear_error(
    app: tuple[TestClient, Engine], storage: Storage
) -> None:
    client, engine = app
    kept = client.post("/api/recording/start").json()["episode_id"]
    time.sleep(1.0)
    client.post("/api/recording/stop")
    storage.read_only(engine)

    refused = client.post("/api/recording/start")
    assert refused.status_code == 507, refused.text
    assert "refused a write" in refused.json()["detail"]
    assert "refused a write" in client.get("/api/state").json()["error"], "the page shows it"
    with client.websocket_connect("/ws") as ws:  # the page records through its WebSocket
        assert ws.receive_json()["type"] == "hello"
        ws.send_json({"type": "action", "action": "record"})
        # The reply to an action is "ok" or "error"; states and camera frames may come first.
        reply = next(m for m in iter(ws.receive_json, None) if m["type"] in ("ok", "error"))
        assert reply["type"] == "error" and "refused a write" in reply["error"], reply
        ws.send_json({"type": "ping"})
        assert any(m["type"] == "pong" for m in (ws.receive_json() for _ in range(20))), (
            "the tab stays connected"
        )
    exclude = {"kind": "exclude", "start": 0, "end": 0}
    edit = client.post(f"/api/episodes/{kept}/edits", json=exclude)
    assert edit.status_code == 507 and "read" in edit.json()["detail"], edit.text
    listed = client.get("/api/episodes")
    assert listed.status_code == 200 and kept in [e["id"] for e in listed.json()]
    _simulation_goes_on(client)

    storage.writable(engine)
    again = client.post("/api/recording/start")
    assert again.status_code == 200, again.text
    assert client.get("/api/state").json()["error"] is None
