"""Shared fixtures: tiny worlds that build in milliseconds."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

import rdlnav  # noqa: F401  (chooses the GL backend before mujoco is imported)
from rdlnav._net import free_port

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


def get_json(url: str, method: str = "GET", body: dict | None = None) -> dict:
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(
        url, data=data, method=method, headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


def start_server(*, db: Path, world: Path | str) -> tuple[subprocess.Popen, str]:
    """`rdlnav serve` in a child process on a free loopback port, once it is healthy."""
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
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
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
