"""Evaluation runs on a Ray cluster (a real local head on loopback) equal the local runs."""

from __future__ import annotations

import os
import secrets
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from rdlnav._net import free_port
from rdlnav.evaluation import evaluate
from rdlnav.settings import get_settings
from tests.evaluation.test_eval import trained  # noqa: F401 (the module's trained model)

RAY = Path(sys.executable).with_name("ray")


@pytest.fixture(scope="module")
def ray_head(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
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


def test_ray_evaluation_equals_the_local_one(
    trained: tuple[Path, Path, str],  # noqa: F811
    ray_head: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    world, models, model_id = trained
    kw = {"models_dir": models, "worlds_dir": world.parent, "runs": 3, "steps": 30, "seed": 4}
    local = evaluate(model_id, str(world), workers=1, out_dir=tmp_path / "local", **kw)
    monkeypatch.setenv("RDLNAV_RAY_ADDRESS", ray_head)
    get_settings.cache_clear()
    try:
        remote = evaluate(model_id, str(world), out_dir=tmp_path / "ray", **kw)
    finally:
        monkeypatch.delenv("RDLNAV_RAY_ADDRESS")
        get_settings.cache_clear()
    import ray

    assert ray.is_initialized(), "the runs went to the Ray cluster"
    pids = {r.get("pid") for r in remote["runs"]}
    assert os.getpid() not in pids
    strip = ("wall_s", "pid")
    assert [{k: v for k, v in r.items() if k not in strip} for r in remote["runs"]] == [
        {k: v for k, v in r.items() if k not in strip} for r in local["runs"]
    ]
    assert remote["mean"] == local["mean"]
