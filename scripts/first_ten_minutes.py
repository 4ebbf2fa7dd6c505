"""Time what a newcomer does after `make run`, as the README's "First ten minutes" table says.

    MUJOCO_GL=egl .venv/bin/python scripts/first_ten_minutes.py          # every row, ~6 min
    MUJOCO_GL=egl .venv/bin/python scripts/first_ten_minutes.py --quick  # the first two rows

`rdlnav serve` runs in a child process on a free loopback port with a fresh data folder (its
own datasets/ and models/, into which it copies the shipped models), and this script does what
the pages do, through the same API: open the drive page's WebSocket, click Watch RDL (twice: a
cold and a warm click), then collect, train and evaluate as the Train & models and Evaluate
pages would. Each row prints with the load average at its end, since the machine may be shared.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

from rdlnav._net import free_port


def _load() -> str:
    return f"({os.getloadavg()[0]:.1f})"


def _request(base: str, path: str, body: dict[str, Any] | None = None) -> Any:  # noqa: ANN401
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        base + path, data=data, headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=300) as resp:
        return json.loads(resp.read())


async def _first_frame(ws_url: str) -> None:
    import websockets

    async with websockets.connect(ws_url, max_size=None) as ws:
        while json.loads(await ws.recv()).get("type") != "frame":
            pass


async def _until_driving(ws_url: str, base: str, model_id: str, world: str) -> float:
    """Seconds from the Watch click (POST /api/drive) to the first state in which the model
    drives and the robot has moved."""
    import websockets

    async with websockets.connect(ws_url, max_size=None) as ws:
        t0 = time.perf_counter()
        click = asyncio.get_running_loop().run_in_executor(
            None, _request, base, "/api/drive", {"driver": f"model:{model_id}", "world": world}
        )
        start: tuple[float, float] | None = None
        while True:
            msg = json.loads(await ws.recv())
            if msg.get("type") != "state" or not click.done():
                continue
            if not (msg["driving"] and msg["driver"] == f"model:{model_id}"):
                continue
            pose = (msg["pose"]["x"], msg["pose"]["y"])
            if start is None:
                start = pose
            elif pose != start:
                return time.perf_counter() - t0


def _job(base: str, body: dict[str, Any]) -> tuple[dict[str, Any], float]:
    t0 = time.perf_counter()
    job = _request(base, "/api/jobs", body)
    while job["status"] in ("queued", "running"):
        time.sleep(1.0)
        job = _request(base, f"/api/jobs/{job['id']}")
    if job["status"] != "succeeded":
        sys.exit(f"{body['kind']} job {job['id']} {job['status']}: {job['error']}")
    return job, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the start and Watch RDL rows")
    args = ap.parse_args()
    data = Path(tempfile.mkdtemp(prefix="rdlnav-ftm-"))
    env = os.environ | {
        "RDLNAV_DATASETS_DIR": str(data / "datasets"),
        "RDLNAV_MODELS_DIR": str(data / "models"),
    }
    port = free_port()
    base, ws_url = f"http://127.0.0.1:{port}", f"ws://127.0.0.1:{port}/ws"
    cmd = [sys.executable, "-m", "rdlnav.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while True:
            try:
                asyncio.run(_first_frame(ws_url))
                break
            except OSError:
                if proc.poll() is not None:
                    sys.exit(f"rdlnav serve exited with {proc.returncode}")
                time.sleep(0.1)
        print(f"serve -> first camera frame over /ws: {time.perf_counter() - t0:.1f} s {_load()}")

        show = _request(base, "/api/drive/showcase")
        if show["model"] is None:
            sys.exit(show["missing"])
        rdl = show["model"]["id"]
        for click in ("cold", "warm"):
            s = asyncio.run(_until_driving(ws_url, base, rdl, show["world"]))
            print(f"Watch {show['label']} ({rdl}), {click} click -> driving: {s:.1f} s {_load()}")
            _request(base, "/api/drive", {"driver": "expert", "world": "train"})
        if args.quick:
            return

        job, s = _job(base, {"kind": "collect"})
        frames = sum(e["frames"] for e in job["result"]["episodes"])
        print(f"collect: {frames} frames in {s:.0f} s, {frames / s:.0f} frames/s {_load()}")

        ae = next(m["id"] for m in _request(base, "/api/models") if m["kind"] == "autoencoder")
        job, s = _job(base, {"kind": "train", "controller": "rdl", "autoencoder_id": ae})
        print(f"train rdl (autoencoder {ae}): {s:.0f} s {_load()}")
        print("  metrics:", json.dumps(job["metrics"], sort_keys=True)[:1500])

        job, s = _job(base, {"kind": "eval", "model": job["result"]["model_id"], "world": "test"})
        ev = _request(base, f"/api/evaluations/{job['result']['evaluation_id']}")
        falls = f"{ev['mean']['failures']['falling']:.1f} ± {ev['std']['failures']['falling']:.1f}"
        print(f"evaluate on test: {falls} falls a run, {s:.0f} s {_load()}")
    finally:
        proc.terminate()
        proc.wait(timeout=30)


if __name__ == "__main__":
    main()
