"""Evaluation runs on a Ray cluster (a real local head on loopback) equal the local runs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rdlnav.evaluation import evaluate
from rdlnav.settings import get_settings

# One test process owns the Ray head (its teardown stops every Ray process of the user).
pytestmark = pytest.mark.xdist_group("ray")


def test_ray_evaluation_equals_the_local_one(
    trained: tuple[Path, Path, str],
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
    pids = {r.get("pid") for r in remote.runs}
    assert os.getpid() not in pids
    strip = ("wall_s", "pid")
    assert [{k: v for k, v in r.items() if k not in strip} for r in remote.runs] == [
        {k: v for k, v in r.items() if k not in strip} for r in local.runs
    ]
    assert remote.mean == local.mean
