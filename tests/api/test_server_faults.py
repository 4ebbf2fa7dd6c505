"""A real server process: killed while recording, and watched by several tabs."""

from __future__ import annotations

import asyncio
import json
import signal
import sqlite3
import time
from pathlib import Path

import websockets

from tests.conftest import get_json, start_server, write_world


def test_sigkill_while_recording_leaves_an_interrupted_episode(tmp_path: Path) -> None:
    db, world = tmp_path / "k.db", write_world(tmp_path)
    proc, base = start_server(db=db, world=world)
    get_json(f"{base}/api/drive", "POST", {"driver": "expert"})
    episode = get_json(f"{base}/api/recording/start", "POST", {"operator": "k"})["episode_id"]
    time.sleep(3.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc, base = start_server(db=db, world=world)
    try:
        listed = {e["id"]: e for e in get_json(f"{base}/api/episodes")}
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert listed[episode]["status"] == "interrupted"
    assert listed[episode]["frames"] >= 4  # committed at least twice a second
    with sqlite3.connect(db) as c:
        assert c.execute("pragma integrity_check").fetchone()[0] == "ok"
        idx = [
            r[0]
            for r in c.execute(
                "select `index` from frame where episode_id=? order by 1", (episode,)
            )
        ]
    assert idx == list(range(listed[episode]["frames"]))


async def _watch(url: str, seconds: float) -> list[dict]:
    async with websockets.connect(url) as ws:
        states, end = [], time.monotonic() + seconds
        while time.monotonic() < end:
            msg = json.loads(await ws.recv())
            if msg["type"] == "state":
                states.append(msg)
            await ws.send(json.dumps({"type": "ping"}))
        return states


def test_three_tabs_watch_while_the_simulation_stays_real_time(tmp_path: Path) -> None:
    proc, base = start_server(db=tmp_path / "t.db", world=write_world(tmp_path))
    try:
        get_json(f"{base}/api/drive", "POST", {"driver": "expert"})
        url = base.replace("http", "ws") + "/ws"

        async def three() -> list[list[dict]]:
            return await asyncio.gather(*(_watch(url, 4.0) for _ in range(3)))

        tabs = asyncio.run(three())
        metrics = get_json(f"{base}/api/metrics")
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    for states in tabs:
        assert len(states) > 60, "each tab gets the state stream at about 30 Hz"
        assert max(s["tabs"] for s in states) == 3
        sim_dt = states[-1]["t"] - states[0]["t"]
        assert sim_dt > 3.0
    assert 0.9 < metrics["real_time_factor"] < 1.1


def test_a_hundred_websocket_cycles_leak_no_tasks_or_threads(tmp_path: Path) -> None:
    proc, base = start_server(db=tmp_path / "c.db", world=write_world(tmp_path))
    url = base.replace("http", "ws") + "/ws"

    async def cycles(n: int) -> None:
        for _ in range(n):
            async with websockets.connect(url) as ws:
                assert json.loads(await ws.recv())["type"] == "hello"

    try:
        asyncio.run(cycles(5))  # warm up: first connections create lasting helpers
        time.sleep(1.0)
        before = get_json(f"{base}/api/metrics")
        asyncio.run(cycles(100))
        time.sleep(1.5)
        after = get_json(f"{base}/api/metrics")
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert after["tabs"] == 0
    assert after["threads"] <= before["threads"], (before, after)
    assert after["tasks"] <= before["tasks"], (before, after)


def test_a_full_disk_stops_the_recording_not_the_simulation(tmp_path: Path) -> None:
    """SQLite's max_page_count makes the database full, as a full disk would."""
    from fastapi.testclient import TestClient
    from sqlalchemy import event
    from sqlmodel import Session

    from rdlnav.api import AppCfg, create_app
    from rdlnav.data import Episode

    db, world = tmp_path / "full.db", write_world(tmp_path)
    app = create_app(AppCfg(world=str(world), db=db, models_dir=tmp_path / "m"))
    with TestClient(app) as client:
        client.post("/api/drive", json={"driver": "expert"})
        episode = client.post("/api/recording/start").json()["episode_id"]
        time.sleep(1.5)  # some frames committed
        engine = app.state.engine

        @event.listens_for(engine, "connect")
        def _full(dbapi_conn, _record) -> None:  # noqa: ANN001
            pages = dbapi_conn.execute("pragma page_count").fetchone()[0]
            dbapi_conn.execute(f"pragma max_page_count = {pages}")

        engine.dispose()  # new connections: the database is now full
        deadline = time.monotonic() + 15
        while client.get("/api/state").json()["recording"] is not None:
            assert time.monotonic() < deadline, "the recording never noticed the full disk"
            time.sleep(0.2)
        state = client.get("/api/state").json()
        t0 = state["t"]
        time.sleep(1.0)
        after = client.get("/api/state").json()
        event.remove(engine, "connect", _full)
        engine.dispose()
        with Session(engine) as s:
            ep = s.get(Episode, episode)
            status, frames = ep.status, ep.frames
    assert "database or disk is full" in state["error"] and f"episode {episode}" in state["error"]
    assert after["t"] > t0 + 0.5 and after["driving"], "the simulation goes on"
    assert status == "interrupted" and frames >= 2, "committed frames are kept"
