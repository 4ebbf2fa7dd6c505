"""Figures measured through a served app: teleop latency, the pose stream, a soak of many
tabs, and the labeler on a long episode."""

from __future__ import annotations

import contextlib
import json
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from rdlnav.world import BuiltWorld

__all__ = ["labeler_figures", "soak_figures", "teleop_figures"]


@contextlib.contextmanager
def _server(world_name: str, db: Path) -> Iterator[str]:
    """`rdlnav serve` in a child process on a free loopback port; yields its base URL."""
    import subprocess
    import sys
    import urllib.request

    from rdlnav._net import free_port

    port = free_port()
    cmd = [
        sys.executable,
        "-m",
        "rdlnav.cli",
        "serve",
        "--port",
        str(port),
        "--world",
        world_name,
        "--db",
        str(db),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(300):
            try:
                urllib.request.urlopen(f"{base}/api/health", timeout=1)
                break
            except OSError:
                time.sleep(0.2)
        yield base
    finally:
        proc.terminate()
        proc.wait(timeout=20)


async def _heartbeat(ws: Any) -> None:  # noqa: ANN401 (a websockets connection)
    """Ping as the drive page does, so the dead-man never stops the robot mid-trial."""
    import asyncio

    while True:
        await ws.send(json.dumps({"type": "ping"}))
        await asyncio.sleep(0.25)


async def _key_latencies(url: str, trials: int) -> list[float]:
    """Key-down sent -> first state message showing the robot turning, in milliseconds."""
    import asyncio

    import websockets

    async with websockets.connect(url, max_size=None) as ws:
        beat = asyncio.create_task(_heartbeat(ws))

        async def until(pred: Callable[[dict[str, Any]], bool]) -> dict[str, Any]:
            while True:
                msg = json.loads(await ws.recv())
                if msg.get("type") == "state" and pred(msg):
                    return msg

        await ws.send(json.dumps({"type": "action", "action": "start"}))
        await until(lambda m: m["driving"])
        out = []
        for i in range(trials):
            key, sign = ("left", 1) if i % 2 == 0 else ("right", -1)
            await until(lambda m: abs(m["yaw_rate_dps"]) < 5)  # straight again
            t0 = time.perf_counter()
            await ws.send(json.dumps({"type": "key", "key": key, "down": True}))
            await until(lambda m, s=sign: s * m["yaw_rate_dps"] > 15)
            out.append((time.perf_counter() - t0) * 1000)
            await ws.send(json.dumps({"type": "key", "key": key, "down": False}))
        beat.cancel()
        return out


def teleop_figures(world_name: str, trials: int) -> dict[str, Any]:
    """Key-to-motion latency (p50, p95), the viewer's pose rate and the live real-time factor."""
    import asyncio
    import urllib.request

    with tempfile.TemporaryDirectory() as tmp, _server(world_name, Path(tmp) / "b.db") as base:
        url = base.replace("http", "ws") + "/ws"
        lat = sorted(asyncio.run(_key_latencies(url, trials)))
        with urllib.request.urlopen(f"{base}/api/metrics") as r:
            metrics = json.loads(r.read())
    return {
        "key_to_motion_ms_p50": lat[len(lat) // 2],
        "key_to_motion_ms_p95": lat[min(len(lat) - 1, int(0.95 * len(lat)))],
        "viewer_pose_updates_per_s": metrics["viewer_updates_per_s"],
        "live_real_time_factor": metrics["real_time_factor"],
    }


async def _soak(base: str, seconds: float, tabs: int) -> list[dict[str, Any]]:
    """One driver holding the seat and `tabs` watchers for `seconds`; metrics every 5 s."""
    import asyncio
    import urllib.request

    import websockets

    url = base.replace("http", "ws") + "/ws"
    end = time.monotonic() + seconds
    samples: list[dict[str, Any]] = []

    async def driver() -> None:
        async with websockets.connect(url) as ws:
            await ws.send(json.dumps({"type": "seat", "take": True}))
            await ws.send(json.dumps({"type": "action", "action": "start"}))
            k = 0
            while time.monotonic() < end:
                key = "left" if k % 2 == 0 else "right"
                await ws.send(json.dumps({"type": "key", "key": key, "down": (k // 2) % 2 == 0}))
                for _ in range(3):  # the heartbeat, well inside the 1 s dead-man
                    await ws.send(json.dumps({"type": "ping"}))
                    await asyncio.sleep(0.3)
                k += 1
                with contextlib.suppress(asyncio.TimeoutError):
                    while True:  # drain what arrived meanwhile
                        await asyncio.wait_for(ws.recv(), 0.001)

    async def watcher() -> None:
        async with websockets.connect(url, max_size=None) as ws:
            while time.monotonic() < end:
                with contextlib.suppress(asyncio.TimeoutError):
                    await asyncio.wait_for(ws.recv(), 1.0)

    def metrics() -> dict[str, Any]:
        with urllib.request.urlopen(f"{base}/api/metrics", timeout=10) as r:
            return json.loads(r.read())

    async def sampler() -> None:
        while time.monotonic() < end:
            await asyncio.sleep(5)
            samples.append(await asyncio.to_thread(metrics))

    await asyncio.gather(driver(), *(watcher() for _ in range(tabs)), sampler())
    return samples


def soak_figures(world_name: str, seconds: float, tabs: int = 10) -> dict[str, Any]:
    """Ten watching tabs and a driver: does the simulation stay real time, memory flat?"""
    import asyncio

    with tempfile.TemporaryDirectory() as tmp, _server(world_name, Path(tmp) / "s.db") as base:
        samples = asyncio.run(_soak(base, seconds, tabs))
    rtf = [s["real_time_factor"] for s in samples if s["real_time_factor"] is not None]
    rss = [s["rss_mb"] for s in samples]
    settled = rss[len(rss) // 4 :] or rss  # after start-up allocations
    return {
        "soak_seconds": seconds,
        "soak_tabs": max(s["tabs"] for s in samples),
        "soak_real_time_factor_min": min(rtf),
        "soak_real_time_factor_mean": sum(rtf) / len(rtf),
        "soak_rss_mb_first_quarter_end": settled[0],
        "soak_rss_mb_end": rss[-1],
        "soak_threads_end": samples[-1]["threads"],
    }


def _long_episode(world: BuiltWorld, name: str, db: Path, frames: int) -> None:
    """Episode 1 of `db`: 200 recorded expert frames, repeated until it has `frames` rows."""
    import sqlite3

    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Recorder, make_engine
    from rdlnav.sim import Simulation

    sim, rec = Simulation(world), Recorder(make_engine(db))
    rec.start(world=name, driver="expert", control_period_s=0.4)
    base_n = 200
    rollout(sim, ExpertController(world), steps=base_n, on_step=rec.add)
    rec.stop()
    sim.close()
    # Grow the episode to `frames` rows by repeating the recorded ones (same sizes).
    with sqlite3.connect(db) as c:
        cols = [r[1] for r in c.execute("pragma table_info(frame)") if r[1] not in ("id",)]
        others = ", ".join(f"`{k}`" for k in cols if k != "index")
        for k in range(1, frames // base_n):
            c.execute(
                f"insert into frame (`index`, {others}) select `index` + {k * base_n},"
                f" {others} from frame where episode_id = 1 and `index` < {base_n}"
            )
        c.execute("update episode set frames = (select count(*) from frame) where id = 1")


def labeler_figures(
    world: BuiltWorld, name: str, frames: int, samples: int = 200
) -> dict[str, Any]:
    """Tracks of a long episode in one request, and frame images while scrubbing (p95).

    Args:
        name: the world as the user named it, for the server and the episode.
    """
    import urllib.request

    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "long.db"
        _long_episode(world, name, db, frames)
        with _server(name, db) as base:
            t0 = time.perf_counter()
            with urllib.request.urlopen(f"{base}/api/episodes/1/tracks") as r:
                n = len(json.loads(r.read())["index"])
            tracks_s = time.perf_counter() - t0
            rng = np.random.default_rng(0)
            lat = []
            for i in rng.integers(0, n, samples):
                t0 = time.perf_counter()
                for kind in ("rgb.jpg", "depth.jpg"):
                    urllib.request.urlopen(f"{base}/api/episodes/1/frames/{i}/{kind}").read()
                lat.append((time.perf_counter() - t0) * 1000)
    lat.sort()
    return {
        "labeler_episode_frames": n,
        "labeler_tracks_s": tracks_s,
        "labeler_frame_images_ms_p50": lat[len(lat) // 2],
        "labeler_frame_images_ms_p95": lat[int(0.95 * (len(lat) - 1))],
    }
