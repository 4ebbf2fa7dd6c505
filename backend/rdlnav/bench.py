"""Benchmarks: each figure is printed beside its ceiling (the raw cost of the same work)."""

from __future__ import annotations

import contextlib
import json
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import mujoco

__all__ = ["run_benchmarks"]

REAL_TIME_GOAL = 15.0
CEILING_GOAL = 0.8
KEY_LATENCY_GOAL_MS = 100
POSE_HZ_GOAL = 30
TRAIN_GOAL_S = 120
INFER_GOAL_MS = 1.0


def _sim_figures(world_name: str, steps: int) -> dict:
    from rdlnav.control import ExpertController, rollout
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(world_name)
    sim = Simulation(world)
    rollout(sim, ExpertController(world), steps=5)
    t0 = time.perf_counter()
    result = rollout(sim, ExpertController(world), steps=steps, start=1)
    ours = steps / (time.perf_counter() - t0)
    # The ceiling: the same simulated time of bare mj_step, plus the camera's render alone.
    substeps = round(sim.control_period_s / sim.model.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(steps):
        for _ in range(substeps):
            mujoco.mj_step(sim.model, sim.data)
    physics_s = time.perf_counter() - t0
    sim.reset(1)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.camera.capture(sim.data)
    render_s = time.perf_counter() - t0
    sim.close()
    ceiling = steps / (physics_s + render_s)
    return {
        "world": world_name,
        "steps": result.steps,
        "control_steps_per_s": ours,
        "ceiling_steps_per_s": ceiling,
        "real_time_factor": ours * sim.control_period_s,
        "rgbd_frames_per_s": steps / render_s,
        "physics_steps_per_s": steps / physics_s,
    }


def _recorder_figures(world_name: str, frames: int) -> dict:
    from sqlalchemy import insert

    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Frame, Recorder, encode_frame, make_engine
    from rdlnav.data.recorder import RecorderCfg
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(world_name)
    sim = Simulation(world)
    observations = []
    rollout(
        sim,
        ExpertController(world),
        steps=frames,
        on_step=lambda obs, cmd: observations.append((obs, cmd)),
    )
    sim.close()
    with tempfile.TemporaryDirectory() as tmp:
        engine = make_engine(Path(tmp) / "bench.db")
        rec = Recorder(engine)
        rec.start(world=world_name, driver="bench", control_period_s=0.4)
        t0 = time.perf_counter()
        for obs, cmd in observations:
            rec.add(obs, cmd)
        rec.stop()
        ours = frames / (time.perf_counter() - t0)
        rows = [
            encode_frame(1, i, obs, cmd, RecorderCfg()) | {"index": i + frames}
            for i, (obs, cmd) in enumerate(observations)
        ]
        t0 = time.perf_counter()
        with engine.begin() as conn:
            conn.execute(insert(Frame), rows)
        raw = frames / (time.perf_counter() - t0)
        engine.dispose()
    return {"recorder_frames_per_s": ours, "raw_insert_rows_per_s": raw}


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


async def _key_latencies(url: str, trials: int) -> list[float]:
    """Key-down sent -> first state message showing the robot turning, in milliseconds."""
    import websockets

    async with websockets.connect(url) as ws:

        async def until(pred) -> dict:  # noqa: ANN001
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
            await ws.send(json.dumps({"type": "ping"}))
            t0 = time.perf_counter()
            await ws.send(json.dumps({"type": "key", "key": key, "down": True}))
            await until(lambda m, s=sign: s * m["yaw_rate_dps"] > 15)
            out.append((time.perf_counter() - t0) * 1000)
            await ws.send(json.dumps({"type": "key", "key": key, "down": False}))
        return out


def _teleop_figures(world_name: str, trials: int) -> dict:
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


async def _soak(base: str, seconds: float, tabs: int) -> list[dict]:
    """One driver holding the seat and `tabs` watchers for `seconds`; metrics every 5 s."""
    import asyncio
    import urllib.request

    import websockets

    url = base.replace("http", "ws") + "/ws"
    end = time.monotonic() + seconds
    samples: list[dict] = []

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

    def metrics() -> dict:
        with urllib.request.urlopen(f"{base}/api/metrics", timeout=10) as r:
            return json.loads(r.read())

    async def sampler() -> None:
        while time.monotonic() < end:
            await asyncio.sleep(5)
            samples.append(await asyncio.to_thread(metrics))

    await asyncio.gather(driver(), *(watcher() for _ in range(tabs)), sampler())
    return samples


def _soak_figures(world_name: str, seconds: float, tabs: int = 10) -> dict:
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


def _learning_figures(world_name: str, frames: int) -> dict:
    """Autoencoder + RDL training time on `frames` noisy-expert frames, and inference latency."""
    from rdlnav.control import ExpertCfg, ExpertController, rollout
    from rdlnav.data import Recorder, make_engine
    from rdlnav.learning import TrainCfg, load_controller, train
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(world_name)
    sim = Simulation(world)
    with tempfile.TemporaryDirectory() as tmp:
        engine = make_engine(Path(tmp) / "learn.db")
        rec = Recorder(engine)
        observations = []
        per_episode = 470
        for i in range(0, frames, per_episode):
            rec.start(world=world_name, driver="expert", control_period_s=0.4)
            rollout(
                sim,
                ExpertController(world, ExpertCfg(noise=0.5), seed=i),
                steps=min(per_episode, frames - i),
                start=i // per_episode,
                on_step=lambda o, c: (rec.add(o, c), observations.append(o)),
            )
            rec.stop()
        sim.close()
        t0 = time.perf_counter()
        record = train(TrainCfg(controller="rdl"), engine=engine, models_dir=Path(tmp) / "m")
        train_s = time.perf_counter() - t0
        controller = load_controller(record.id, Path(tmp) / "m")
        t0 = time.perf_counter()
        for obs in observations:
            controller.act(obs)
        infer_ms = (time.perf_counter() - t0) / len(observations) * 1000
        engine.dispose()
    return {
        "train_frames": frames,
        "ae_plus_rdl_train_s": train_s,
        "inference_ms_per_step": infer_ms,
    }


def _labeler_figures(world_name: str, frames: int, samples: int = 200) -> dict:
    """Tracks of a long episode in one request, and frame images while scrubbing (p95)."""
    import sqlite3
    import urllib.request

    import numpy as np

    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Recorder, make_engine
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "long.db"
        world = load_world(world_name)
        sim, rec = Simulation(world), Recorder(make_engine(db))
        rec.start(world=world_name, driver="expert", control_period_s=0.4)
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
        with _server(world_name, db) as base:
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


def run_benchmarks(
    *,
    world: str,
    steps: int,
    as_json: bool,
    trials: int = 20,
    learning_frames: int = 5640,
    soak_s: float = 0,
) -> int:
    """Run the benchmarks and print them; returns the process exit code."""
    if soak_s:
        soak = _soak_figures(world, soak_s)
        if as_json:
            print(json.dumps(soak))
        else:
            print(
                f"soak: {soak['soak_tabs']} tabs (10 watchers and a driver) for "
                f"{soak_s:.0f} s: real-time factor min {soak['soak_real_time_factor_min']:.2f}, "
                f"mean {soak['soak_real_time_factor_mean']:.2f} (goal >= 0.9); resident memory "
                f"{soak['soak_rss_mb_first_quarter_end']:.0f} MB after the first quarter, "
                f"{soak['soak_rss_mb_end']:.0f} MB at the end (goal: flat)"
            )
        return 0
    sim = _sim_figures(world, steps)
    rec = _recorder_figures(world, min(steps, 200))
    tele = _teleop_figures(world, trials)
    learn = _learning_figures(world, learning_frames) if learning_frames else {}
    lab = _labeler_figures(world, 18_000)
    if as_json:
        print(json.dumps(sim | rec | tele | learn | lab))
        return 0
    print(f"world {world}, {steps} control steps, cameras rendered every step")
    print(
        f"  headless control steps/s   {sim['control_steps_per_s']:8.1f}   "
        f"= {sim['real_time_factor']:.1f}x real time (goal >= {REAL_TIME_GOAL:.0f}x)"
    )
    print(
        f"  ceiling (mj_step + render) {sim['ceiling_steps_per_s']:8.1f}   "
        f"ratio {sim['control_steps_per_s'] / sim['ceiling_steps_per_s']:.2f} "
        f"(goal >= {CEILING_GOAL})"
    )
    print(f"  RGB-D frames/s (one pass)  {sim['rgbd_frames_per_s']:8.1f}")
    print(
        f"  recorder frames/s          {rec['recorder_frames_per_s']:8.1f}   "
        f"raw SQLite inserts of encoded rows/s {rec['raw_insert_rows_per_s']:.0f}   ratio "
        f"{rec['recorder_frames_per_s'] / rec['raw_insert_rows_per_s']:.2f} (the recorder also "
        f"encodes the images)"
    )
    print(
        f"  teleop key-to-motion ms    p50 {tele['key_to_motion_ms_p50']:.0f}, "
        f"p95 {tele['key_to_motion_ms_p95']:.0f}   (goal p95 < {KEY_LATENCY_GOAL_MS} ms; "
        f"includes the 30 Hz state stream)"
    )
    print(
        f"  viewer pose updates/s      {tele['viewer_pose_updates_per_s']:8.1f}   "
        f"(goal >= {POSE_HZ_GOAL}); live sim {tele['live_real_time_factor']}x real time"
    )
    if learn:
        print(
            f"  autoencoder + RDL training {learn['ae_plus_rdl_train_s']:8.1f} s on "
            f"{learn['train_frames']} frames (goal < {TRAIN_GOAL_S} s)"
        )
        print(
            f"  inference per control step {learn['inference_ms_per_step']:8.3f} ms "
            f"(goal < {INFER_GOAL_MS} ms; {100 * learn['inference_ms_per_step'] / 400:.2f}% of "
            f"the 400 ms control period)"
        )
    print(
        f"  labeler, {lab['labeler_episode_frames']}-frame episode: tracks in one request "
        f"{lab['labeler_tracks_s']:.2f} s; a frame's two images p50 "
        f"{lab['labeler_frame_images_ms_p50']:.0f} ms, p95 "
        f"{lab['labeler_frame_images_ms_p95']:.0f} ms (goal p95 < 100 ms)"
    )
    return 0
