"""`rdlnav eval`: the protocol on a tiny world, repeatability, the figure, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rdlnav.evaluation import EvalError, evaluate, list_evaluations
from rdlnav.learning import ModelError
from rdlnav.sim.failures import FAILURE_KEYS
from tests.conftest import write_world

PNG = b"\x89PNG\r\n\x1a\n"


def test_runs_start_apart_and_the_figure_is_written(
    trained: tuple[Path, Path, str], tmp_path: Path
) -> None:
    world, models, model_id = trained
    doc = evaluate(
        model_id, str(world), models_dir=models, worlds_dir=world.parent, runs=2, steps=25
    )
    assert doc.controller == "rdl" and doc.world == "tiny"
    assert [r["start"] for r in doc.runs] == [0, 1]
    first = [r["path"][0] for r in doc.runs]
    assert first[0] != first[1], "a different start point per run"
    for r in doc.runs:
        assert set(r["failures"]) == set(FAILURE_KEYS) and r["steps"] == 25
        assert r["distance_m"] > 0.5
    falls = [r["failures"]["falling"] for r in doc.runs]
    assert doc.mean["failures"]["falling"] == pytest.approx(sum(falls) / 2)
    folder = Path(doc.path)
    assert folder == models / "evaluations" / f"{model_id}-tiny-s0-2x25"
    assert (folder / "trajectories.png").read_bytes()[:8] == PNG
    assert (folder / "trajectories.png").stat().st_size > 20_000
    stored = list_evaluations(models / "evaluations", world="tiny")
    assert [e["id"] for e in stored] == [doc.id] and "path" not in stored[0]["runs"][0]


def test_same_model_same_seed_same_numbers_however_many_workers(
    trained: tuple[Path, Path, str], tmp_path: Path
) -> None:
    world, models, model_id = trained
    kw = {"models_dir": models, "worlds_dir": world.parent, "runs": 2, "steps": 40}
    a = evaluate(model_id, str(world), workers=1, out_dir=tmp_path / "a", **kw)
    b = evaluate(model_id, str(world), workers=2, out_dir=tmp_path / "b", **kw)
    strip = ("wall_s", "pid")  # when and where a run ran, not what it did
    runs_a = [{k: v for k, v in r.items() if k not in strip} for r in a.runs]
    runs_b = [{k: v for k, v in r.items() if k not in strip} for r in b.runs]
    assert runs_a == runs_b
    c = evaluate(model_id, str(world), seed=1, out_dir=tmp_path / "c", **kw)
    assert c.runs[0]["path"] == a.runs[1]["path"], "seed 1 run 0 starts where run 1 did"


def test_cli_json_last_line(tmp_path: Path) -> None:
    world = write_world(tmp_path)
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rdlnav.cli",
            "eval",
            "--model",
            "expert",
            "--world",
            str(world),
            "--runs",
            "2",
            "--steps",
            "20",
            "--out",
            str(tmp_path / "ev"),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    assert doc["model"] == "expert" and doc["world"] == "tiny" and len(doc["runs"]) == 2
    assert set(doc["mean"]["failures"]) == set(FAILURE_KEYS)
    assert set(doc["runs"][0]) >= {"failures", "distance_m", "steps", "start"}
    assert "Falling and losing balance" in out.stdout
    assert (tmp_path / "ev" / "trajectories.png").is_file()
    assert json.loads((tmp_path / "ev" / "results.json").read_text())["runs"][0]["path"]


def test_bad_models_and_worlds_are_named(trained: tuple[Path, Path, str], tmp_path: Path) -> None:
    world, models, _ = trained
    kw = {"models_dir": models, "worlds_dir": world.parent}
    with pytest.raises(ModelError, match="no model 'nope'"):
        evaluate("nope", str(world), **kw)
    ae = next(p.name for p in models.iterdir() if p.name.startswith("autoencoder"))
    with pytest.raises(ModelError, match="not a controller"):
        evaluate(ae, str(world), **kw)
    with pytest.raises(EvalError, match="runs and steps must be positive"):
        evaluate("expert", str(world), runs=0, **kw)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "rdlnav.cli",
            "eval",
            "--model",
            "expert",
            "--world",
            str(tmp_path / "missing.toml"),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "missing.toml: no such world file" in r.stderr
