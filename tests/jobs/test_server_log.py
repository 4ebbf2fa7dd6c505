"""The server's log: time, level and logger on every line, an access log, and one line per
change of a job's state, with the reason of a failure in the pages' words."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

from rdlnav._net import free_port
from tests.conftest import get_json, record_demos, write_world

_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} (DEBUG|INFO|WARNING|ERROR) [\w.]+: ")


def _serve(tmp_path: Path, log: Path) -> tuple[subprocess.Popen, str]:
    world = write_world(tmp_path)
    record_demos(tmp_path / "d.db", world)
    port = free_port()
    cmd = [sys.executable, "-m", "rdlnav.cli", "serve", "--port", str(port)]
    cmd += ["--db", str(tmp_path / "d.db"), "--world", str(world)]
    env = os.environ | {"RDLNAV_MODELS_DIR": str(tmp_path / "models")}
    with log.open("w") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        try:
            if get_json(f"{base}/api/health")["simulation"]:
                return proc, base
        except OSError:
            time.sleep(0.3)
    proc.kill()
    raise AssertionError("rdlnav serve did not become healthy")


def test_the_log_has_times_levels_an_access_log_and_job_states(tmp_path: Path) -> None:
    log = tmp_path / "serve.log"
    proc, base = _serve(tmp_path, log)
    try:
        job = get_json(f"{base}/api/jobs", "POST", {"episodes": "tag=nothing"})
        deadline = time.monotonic() + 90
        while get_json(f"{base}/api/jobs/{job['id']}")["status"] in ("queued", "running"):
            assert time.monotonic() < deadline, "the job did not end"
            time.sleep(0.3)
        time.sleep(1.0)  # the executor's watch logs within 0.3 s
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    lines = [line for line in log.read_text().splitlines() if line.strip()]
    assert lines and all(_LINE.match(line) for line in lines), lines[:5]
    assert any(' uvicorn.access: 127.0.0.1:' in ln and '"GET /api/health HTTP/1.1" 200' in ln
               for ln in lines)
    jid = job["id"]
    states = [ln.split(": ", 1)[1] for ln in lines if "rdlnav.jobs.executor:" in ln]
    assert states[0] == f"job {jid} (train rdl) queued", states
    assert states[1] == f"job {jid} (train rdl) running", states
    assert states[2].startswith(f"job {jid} (train rdl) failed: no episodes match"), states
    assert "training page" in states[2] and "--episodes" not in states[2]
    assert any(" WARNING rdlnav.jobs.executor: " in ln for ln in lines)
