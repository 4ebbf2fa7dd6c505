"""A real server process, on SQLite and on PostgreSQL: killed while recording, and watched by
several tabs."""

from __future__ import annotations

import asyncio
import json
import signal
import time
from pathlib import Path

import websockets

from tests.conftest import assert_intact, db_rows, get_json, serving, start_server, write_world


def test_sigkill_while_recording_leaves_an_interrupted_episode(tmp_path: Path, db_url: str) -> None:
    world = write_world(tmp_path)
    proc, base = start_server(db=db_url, world=world, home=tmp_path)
    get_json(f"{base}/api/drive", "POST", {"driver": "expert"})
    episode = get_json(f"{base}/api/recording/start", "POST", {"operator": "k"})["episode_id"]
    time.sleep(3.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    with serving(db=db_url, world=world, home=tmp_path) as base:
        listed = {e["id"]: e for e in get_json(f"{base}/api/episodes")}
    assert listed[episode]["status"] == "interrupted"
    assert listed[episode]["frames"] >= 4  # committed at least twice a second
    assert_intact(db_url)
    rows = db_rows(db_url, 'select "index" from frame where episode_id = :e order by 1', e=episode)
    assert [r[0] for r in rows] == list(range(listed[episode]["frames"]))


async def _watch(url: str, seconds: float) -> list[dict]:
    async with websockets.connect(url) as ws:
        states, end = [], time.monotonic() + seconds
        while time.monotonic() < end:
            msg = json.loads(await ws.recv())
            if msg["type"] == "state":
                states.append(msg)
            await ws.send(json.dumps({"type": "ping"}))
        return states


def test_three_tabs_watch_while_the_simulation_stays_real_time(tmp_path: Path, db_url: str) -> None:
    with serving(db=db_url, world=write_world(tmp_path), home=tmp_path) as base:
        get_json(f"{base}/api/drive", "POST", {"driver": "expert"})
        url = base.replace("http", "ws") + "/ws"

        async def three() -> list[list[dict]]:
            return await asyncio.gather(*(_watch(url, 4.0) for _ in range(3)))

        tabs = asyncio.run(three())
        metrics = get_json(f"{base}/api/metrics")
    for states in tabs:
        assert len(states) > 60, "each tab gets the state stream at about 30 Hz"
        assert max(s["tabs"] for s in states) == 3
        sim_dt = states[-1]["t"] - states[0]["t"]
        assert sim_dt > 3.0
    assert 0.9 < metrics["real_time_factor"] < 1.1


def test_a_hundred_websocket_cycles_leak_no_tasks_or_threads(tmp_path: Path, db_url: str) -> None:
    proc, base = start_server(db=db_url, world=write_world(tmp_path), home=tmp_path)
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
