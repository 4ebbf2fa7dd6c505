"""Shared fixtures: tiny worlds that build in milliseconds."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

import rdlnav  # noqa: F401  (chooses the GL backend before mujoco is imported)
from rdlnav._net import free_port
from tests.clients import app_cfg

if TYPE_CHECKING:
    from collections.abc import Iterator, Sequence

    from fastapi.testclient import TestClient

TINY_WORLD = """
name = "tiny"
[terrain]
size = [16.0, 16.0]
resolution = 0.1
seed = 1
roughness_amplitude = 0.0
{extra_terrain}
[route]
points = [[-4, 4], [4, 4], [4, -4], [-4, -4], [-4, 4]]
desired_offset_m = 0.95
[[starts]]
s = 1.0
[[starts]]
s = 9.0
"""


def write_world(tmp_path: Path, extra_terrain: str = "", text: str | None = None) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(text if text is not None else TINY_WORLD.format(extra_terrain=extra_terrain))
    return path


@pytest.fixture
def tiny_world_path(tmp_path: Path) -> Path:
    return write_world(tmp_path)


@pytest.fixture
def tiny_world(tiny_world_path: Path):  # noqa: ANN201
    from rdlnav.world import load_world

    return load_world(tiny_world_path)


def get_json(
    url: str, method: str = "GET", body: dict | None = None, headers: dict | None = None
) -> dict:
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(
        url,
        data=data,
        method=method,
        headers={"Content-Type": "application/json"} | (headers or {}),
    )
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


def start_server(
    *,
    db: Path | str,
    world: Path | str,
    home: Path,
    token: str | None = None,
    shipped: Path | None = None,
    reference: Path | None = None,
    args: Sequence[str] = (),
) -> tuple[subprocess.Popen, str]:
    """`rdlnav serve` in a child process on a free loopback port, once it is healthy.

    db: a SQLite file or a database URL; home: the folder for its models, evaluations and
    exports (never the checkout's); shipped: the shipped models it installs (default none);
    reference: the folder of the reproduction its evaluation page shows (default none);
    args: more of `rdlnav serve`'s options.
    """
    port = free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rdlnav.cli",
            "serve",
            "--port",
            str(port),
            "--db",
            str(db),
            "--world",
            str(world),
            *args,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=os.environ
        | {
            "RDLNAV_MODELS_DIR": str(home / "models"),
            "RDLNAV_DATASETS_DIR": str(home / "datasets"),
            "RDLNAV_SHIPPED_MODELS_DIR": str(shipped or home / "no-shipped-models"),
            "RDLNAV_REFERENCE_DIR": str(reference or home / "no-reference"),
        }
        | ({"RDLNAV_TOKEN": token} if token else {}),
    )
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        try:
            headers = {"Authorization": f"Bearer {token}"} if token else {}
            if get_json(f"{base}/api/health", headers=headers)["simulation"]:
                return proc, base
        except OSError:
            time.sleep(0.3)
    proc.kill()
    raise AssertionError("rdlnav serve did not become healthy")


@contextmanager
def serving(
    *,
    db: Path | str,
    world: Path | str,
    home: Path,
    token: str | None = None,
    shipped: Path | None = None,
    reference: Path | None = None,
    args: Sequence[str] = (),
) -> Iterator[str]:
    """`start_server`'s base URL; the server is stopped on the way out (killed if it has not
    stopped within 20 s, so that it never outlives the test)."""
    proc, base = start_server(
        db=db,
        world=world,
        home=home,
        token=token,
        shipped=shipped,
        reference=reference,
        args=args,
    )
    try:
        yield base
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


def record_demos(db: Path | str, world_path: Path) -> None:
    """Two noisy-expert episodes tagged demo and one random drive, 40 steps each."""
    from rdlnav.control import ExpertCfg, ExpertController, RandomWalkController, rollout
    from rdlnav.data import Recorder, make_engine
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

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
def app_client(tmp_path: Path, db_url: str) -> Iterator[TestClient]:
    """The app in-process on the tiny world, with record_demos' episodes in its database
    (each test twice: on SQLite and on PostgreSQL)."""
    from fastapi.testclient import TestClient

    from rdlnav.api import create_app

    world = write_world(tmp_path)
    record_demos(db_url, world)
    app = create_app(app_cfg(world=str(world), db=db_url, models_dir=tmp_path / "m"))
    with TestClient(app) as c:
        yield c


def wait_job(client: TestClient, job_id: int, statuses: set[str], timeout: float = 90) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = client.get(f"/api/jobs/{job_id}").json()
        if job["status"] in statuses:
            return job
        time.sleep(0.3)
    raise AssertionError(f"job {job_id} stayed {job['status']}")


# -- databases: every data-layer and API test runs on SQLite and on a real PostgreSQL ----------


def _pg_bin() -> Path | None:
    found = sorted(Path("/usr/lib/postgresql").glob("*/bin/pg_ctl"))
    return found[-1].parent if found else None


@pytest.fixture(scope="session")
def postgres() -> Iterator[str]:
    """A private PostgreSQL server on a loopback port for the session; yields its base URL."""
    import pwd
    import shutil
    import tempfile

    bin_dir = _pg_bin()
    if bin_dir is None:
        pytest.fail("PostgreSQL is not installed (`make test` installs Debian's postgresql)")
    root = Path(tempfile.mkdtemp(prefix="rdlnav-pg-"))
    as_pg: list[str] = []
    if os.geteuid() == 0:  # the server refuses to run as root
        pg = pwd.getpwnam("postgres")
        os.chown(root, pg.pw_uid, pg.pw_gid)
        as_pg = ["runuser", "-u", "postgres", "--"]
    data, port = root / "data", free_port()
    run = lambda *a: subprocess.run([*as_pg, *a], check=True, capture_output=True, timeout=120)  # noqa: E731
    run(str(bin_dir / "initdb"), "-D", str(data), "-A", "trust", "-U", "rdlnav", "--no-sync")
    opts = f"-p {port} -k {root} -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=200"
    run(
        str(bin_dir / "pg_ctl"), "-D", str(data), "-o", opts, "-l", str(root / "log"), "-w", "start"
    )
    try:
        yield f"postgresql+psycopg://rdlnav@127.0.0.1:{port}"
    finally:
        run(str(bin_dir / "pg_ctl"), "-D", str(data), "-m", "immediate", "stop")
        shutil.rmtree(root, ignore_errors=True)


DB_KINDS = ["sqlite", "postgresql"]


def new_database(request: pytest.FixtureRequest, kind: str, folder: Path) -> str:
    """A fresh, empty database: a SQLite file in `folder`, or a new database on the session's
    PostgreSQL server."""
    if kind == "sqlite":
        return str(folder / "test.db")
    import uuid

    import psycopg

    base = request.getfixturevalue("postgres")
    name = f"t_{uuid.uuid4().hex[:16]}"
    with psycopg.connect(base.replace("+psycopg", "") + "/postgres", autocommit=True) as c:
        c.execute(f"create database {name}")
    return f"{base}/{name}"


@pytest.fixture(params=DB_KINDS)
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """Every test using it runs twice: on a fresh SQLite file and on a fresh PostgreSQL
    database."""
    return new_database(request, request.param, tmp_path)


def db_rows(db: str | Path, sql: str, **params: object) -> list[tuple]:
    """The rows of one SQL query on a SQLite file or a database URL."""
    from sqlalchemy import create_engine, text

    url = str(db) if "://" in str(db) else f"sqlite:///{db}"
    engine = create_engine(url)
    try:
        with engine.connect() as c:
            return [tuple(r) for r in c.execute(text(sql), params)]
    finally:
        engine.dispose()


def assert_intact(db: str | Path) -> None:
    """The engine's own integrity check passes: SQLite's integrity_check, or PostgreSQL's
    amcheck over every table (with its TOAST data) and every B-tree index."""
    if "://" not in str(db):
        assert db_rows(db, "pragma integrity_check") == [("ok",)]
        return
    import psycopg

    with psycopg.connect(str(db).replace("+psycopg", ""), autocommit=True) as c:
        c.execute("create extension if not exists amcheck")
        tables = c.execute(
            "select oid::regclass::text from pg_class "
            "where relkind = 'r' and relnamespace = 'public'::regnamespace"
        ).fetchall()
        assert tables, "no tables to check"
        for (table,) in tables:
            damage = c.execute(
                "select * from verify_heapam(%s::regclass, check_toast => true)", (table,)
            ).fetchall()
            assert damage == [], (table, damage)
        indexes = c.execute(
            "select i.indexrelid::regclass::text from pg_index i "
            "join pg_class t on t.oid = i.indrelid "
            "join pg_am a on a.oid = (select relam from pg_class where oid = i.indexrelid) "
            "where t.relnamespace = 'public'::regnamespace and a.amname = 'btree'"
        ).fetchall()
        assert indexes, "no indexes to check"
        for (index,) in indexes:
            c.execute("select bt_index_check(%s::regclass, true)", (index,))


# -- a Ray cluster of one node ---------------------------------------------------------------

RAY = Path(sys.executable).with_name("ray")


@pytest.fixture(scope="session")
def ray_head(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A real Ray head on a loopback port (2 CPUs, token authentication on); its address."""
    import secrets
    import shutil

    port = free_port()
    tmp = tmp_path_factory.mktemp("ray")
    # Ray's token authentication stays on: the head and this driver share a fresh token.
    token = tmp / "auth_token"
    token.write_text(secrets.token_hex(32))
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)
    env = os.environ | {"RAY_USAGE_STATS_ENABLED": "0", "MUJOCO_GL": "egl"}
    subprocess.run(
        [
            str(RAY),
            "start",
            "--head",
            "--node-ip-address=127.0.0.1",
            f"--port={port}",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--disable-usage-stats",
            "--object-store-memory=200000000",
            f"--temp-dir={tmp}",
        ],
        check=True,
        capture_output=True,
        timeout=180,
        env=env,
    )
    try:
        yield f"127.0.0.1:{port}"
    finally:
        import ray

        ray.shutdown()
        subprocess.run([str(RAY), "stop", "--force"], capture_output=True, timeout=120, env=env)
        os.environ.pop("RAY_AUTH_TOKEN_PATH", None)
        shutil.rmtree(tmp, ignore_errors=True)
