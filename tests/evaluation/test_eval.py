"""`rdlnav eval`: the protocol on a tiny world, repeatability, the figure, Table I, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rdlnav.data import make_engine
from rdlnav.evaluation import (
    EvalError,
    check_claim,
    evaluate,
    list_evaluations,
    markdown_table,
    table_one,
)
from rdlnav.learning import ModelError, TrainCfg, train
from rdlnav.learning.nets import RDLCfg
from rdlnav.sim.failures import FAILURE_KEYS
from tests.conftest import DB_KINDS, new_database, record_demos, write_world

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module", params=DB_KINDS)
def trained(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, Path, str]:
    """A tiny world and an RDL model trained (briefly) on demonstrations recorded in it, on
    each database engine."""
    tmp = tmp_path_factory.mktemp("eval")
    world, db = write_world(tmp), new_database(request, request.param, tmp)
    record_demos(db, world)
    cfg = TrainCfg(controller="rdl", episodes="tag=demo", rdl=RDLCfg(epochs=5))
    rec = train(cfg, engine=make_engine(db), models_dir=tmp / "models")
    return world, tmp / "models", rec.id


def test_runs_start_apart_and_the_figure_is_written(
    trained: tuple[Path, Path, str], tmp_path: Path
) -> None:
    world, models, model_id = trained
    doc = evaluate(
        model_id, str(world), models_dir=models, worlds_dir=world.parent, runs=2, steps=25
    )
    assert doc["controller"] == "rdl" and doc["world"] == "tiny"
    assert [r["start"] for r in doc["runs"]] == [0, 1]
    first = [r["path"][0] for r in doc["runs"]]
    assert first[0] != first[1], "a different start point per run"
    for r in doc["runs"]:
        assert set(r["failures"]) == set(FAILURE_KEYS) and r["steps"] == 25
        assert r["distance_m"] > 0.5
    falls = [r["failures"]["falling"] for r in doc["runs"]]
    assert doc["mean"]["failures"]["falling"] == pytest.approx(sum(falls) / 2)
    folder = Path(doc["path"])
    assert folder == models / "evaluations" / f"{model_id}-tiny-s0-2x25"
    assert (folder / "trajectories.png").read_bytes()[:8] == PNG
    assert (folder / "trajectories.png").stat().st_size > 20_000
    stored = list_evaluations(models / "evaluations", world="tiny")
    assert [e["id"] for e in stored] == [doc["id"]] and "path" not in stored[0]["runs"][0]


def test_same_model_same_seed_same_numbers_however_many_workers(
    trained: tuple[Path, Path, str], tmp_path: Path
) -> None:
    world, models, model_id = trained
    kw = {"models_dir": models, "worlds_dir": world.parent, "runs": 2, "steps": 40}
    a = evaluate(model_id, str(world), workers=1, out_dir=tmp_path / "a", **kw)
    b = evaluate(model_id, str(world), workers=2, out_dir=tmp_path / "b", **kw)
    strip = ("wall_s", "pid")  # when and where a run ran, not what it did
    runs_a = [{k: v for k, v in r.items() if k not in strip} for r in a["runs"]]
    runs_b = [{k: v for k, v in r.items() if k not in strip} for r in b["runs"]]
    assert runs_a == runs_b
    c = evaluate(model_id, str(world), seed=1, out_dir=tmp_path / "c", **kw)
    assert c["runs"][0]["path"] == a["runs"][1]["path"], "seed 1 run 0 starts where run 1 did"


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


def _runs(falls: list[int], near: list[int]) -> list[dict]:
    return [
        {"failures": dict.fromkeys(FAILURE_KEYS, 0) | {"falling": f, "too_near_wall": n}}
        for f, n in zip(falls, near, strict=True)
    ]


def test_table_one_and_the_claim_check() -> None:
    table = table_one(
        {
            "sdl": _runs([12, 11, 13], [2, 3, 1]),
            "rdl": _runs([2, 1, 3], [2, 2, 2]),
            "mlp-lstm": _runs([15, 16, 14], [40, 50, 60]),
        }
    )
    assert [c["key"] for c in table["columns"]] == ["sdl", "rdl", "mlp-lstm"]
    falls = table["rows"][0]
    assert falls["key"] == "falling" and falls["cells"]["sdl"]["mean"] == 12.0
    assert falls["cells"]["sdl"]["std"] == 1.0 and falls["cells"]["rdl"]["paper"] == 1.6
    assert check_claim(table)["holds"] is True
    md = markdown_table(table)
    assert "| Falling and losing balance | 12.0 ± 1.0 | 13 | 2.0 ± 1.0 | 1.6 |" in md
    # Overlapping spreads: the margin is no longer beyond the run-to-run spread.
    close = table_one(
        {
            "sdl": _runs([4, 1, 7], [0, 0, 0]),
            "rdl": _runs([2, 1, 3], [0, 0, 0]),
            "mlp-lstm": _runs([15, 16, 14], [0, 0, 0]),
        }
    )
    claim = check_claim(close)
    assert claim["holds"] is False
    assert [c["holds"] for c in claim["checks"]] == [False, True, True, True]
    assert check_claim(table_one({"rdl": _runs([1], [1])}))["holds"] is None


def test_pits_met_counts_passing_close_by_and_falling_in(tmp_path: Path) -> None:
    from rdlnav.evaluation.protocol import PitEncounters, RunSpec, run_one
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    # Pits 2 m out from the top wall, which the expert passes at ~0.95 m: one in the first
    # step from the start pose (s = 1.0, x = -3), one further on; and one far off.
    beside = ", ".join(
        f"{{x = {x}, y = {y}, radius = 0.4, depth = 0.7}}"
        for x, y in ((-2.95, 6.0), (0.0, 6.0), (6.5, 6.5))
    )
    world = write_world(tmp_path, f"pits = [{beside}]")
    r = run_one(RunSpec(model="expert", world=str(world), index=0, start=0, seed=0, steps=40))
    assert r["failures"]["falling"] == 0 and r["pits_met"] == 2

    # Straight into a pit on the path: the fall is a meeting, once, not again past the rim.
    ahead = "pits = [{x = 0.2, y = 4.95, radius = 0.8, depth = 0.7}]"
    w = load_world(write_world(tmp_path, ahead))
    sim, pits = Simulation(w), PitEncounters(w)
    obs = sim.reset(0)
    falls = 0
    for _ in range(30):
        was_falling = obs.failures.falling
        obs = sim.step(0.0)
        falls += obs.failures.falling and not was_falling
        pits.update(obs, fell=obs.failures.falling and not was_falling)
    sim.close()
    assert falls >= 1 and pits.met == falls
