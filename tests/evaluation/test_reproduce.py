"""`rdlnav reproduce --quick`: the whole experiment, small, produces the report and figures."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from rdlnav.sim.failures import FAILURE_KEYS


def test_reproduce_quick_writes_report_results_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    env = os.environ | {"RDLNAV_MODELS_DIR": str(tmp_path / "registry")}
    r = subprocess.run(
        [sys.executable, "-m", "rdlnav.cli", "reproduce", "--quick", "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    last = json.loads(r.stdout.strip().splitlines()[-1])
    assert last["out"] == str(out) and set(last["timings_s"]) >= {"data", "train", "eval"}

    doc = json.loads((out / "results.json").read_text())
    assert set(doc["controllers"]) == {"sdl", "rdl", "mlp-lstm", "mlp", "rdl-grid", "expert"}
    for kind in ("sdl", "rdl", "mlp-lstm", "mlp", "rdl-grid"):
        runs = doc["controllers"][kind]["runs"]
        assert len(runs) == 2, "one run per seed"
        assert [r["start"] for r in runs] == [0, 1]
        assert all(set(r["failures"]) == set(FAILURE_KEYS) for r in runs)
        assert len({r["model_id"] for r in runs}) == 2, "each seed its own model"
        assert (out / doc["figures"][kind]).read_bytes()[:4] == b"\x89PNG"
    assert doc["paper"]["rdl"] == {"falling": 1.6, "too_near_wall": 10.6}
    assert doc["data"]["demo_frames"] == 480 and doc["data"]["random_frames"] == 160
    assert doc["claim"]["holds"] in (True, False) and len(doc["claim"]["checks"]) == 4
    # The shared autoencoder: one of two seeds, chosen by its RDL models on the Train world;
    # those models are Table I's RDL, and SDL and the RDL models share it.
    choice = doc["autoencoder_choice"]
    assert [c["seed"] for c in choice["candidates"]] == [0, 1]
    best = min(choice["candidates"], key=lambda c: (c["val_score"], c["seed"]))
    assert choice["chosen"] == best["autoencoder_id"]
    by_kind = {
        k: {m["autoencoder_id"] for m in doc["models"] if m["controller"] == k}
        for k in ("sdl", "rdl")
    }
    assert by_kind == {"sdl": {choice["chosen"]}, "rdl": {choice["chosen"]}}
    rdl_models = [m["model_id"] for m in doc["models"] if m["controller"] == "rdl"]
    assert rdl_models == best["models"]
    assert all(len(c["val_scores"]) == 2 for c in choice["candidates"])

    report = (out / "REPORT.md").read_text()
    assert "## Table I: ours beside the paper's" in report
    assert "The autoencoder was chosen among 2 seeds" in report
    assert "| Falling and losing balance (events) |" in report and "| 13 |" in report
    assert "![rdl](figures/rdl.png)" in report and "## Environment" in report
    assert "MLP (no memory)" in report and "![mlp](figures/mlp.png)" in report
    assert "| controller | falls at pits on the path | falls at outer pits |" in report
    assert "| pits met (per run) | of them fallen into |" in report
    runs = [r for v in doc["controllers"].values() for r in v["runs"]]
    assert all(isinstance(r["pits_met"], int) and r["pits_met"] >= 0 for r in runs)
    # The evaluation page finds the reproduction's evaluations, grouped.
    stored = sorted(p.name for p in (tmp_path / "registry" / "evaluations").iterdir())
    kinds = ("expert", "mlp", "mlp-lstm", "rdl", "rdl-dagger", "rdl-grid", "sdl")
    assert stored == [f"{doc['group']}-{k}" for k in kinds]
    folder = tmp_path / "registry" / "evaluations" / stored[4]
    dagger = json.loads((folder / "results.json").read_text())
    assert dagger["worlds"] == ["test", "gen-101"] and len(dagger["runs"]) == 4
    assert (folder / "trajectories-gen-101.png").exists()
    assert "RDL without autoencoder" in report and "**What the autoencoder does.**" in report

    # Beyond the paper: one DAgger round from each RDL seed's model, measured on the Test and
    # the generated world.
    (loop0, loop1) = doc["dagger_loops"]
    assert [r["round"] for r in loop0["rounds"]] == [0, 1]
    assert loop0["rounds"][0]["model_id"] == doc["controllers"]["rdl"]["runs"][0]["model_id"]
    rows = [(r["controller"], r["round"]) for r in doc["dagger"]]
    assert rows == [("rdl", 0), ("rdl", 1), ("rdl", "chosen"), ("expert", None)]
    assert loop0["chosen"] == 1 and doc["dagger"][2]["rounds"] == [1, 1]  # one round: it
    assert set(doc["dagger"][2]["worlds"]) == {"test", "gen-101"}
    assert len(doc["dagger_runs"]["rdl@chosen"]) == 4  # per seed: the Test world and gen-101
    # Round 1's row: its Test-world runs only, the same runs as the chosen row's there.
    on_test = [r for r in doc["dagger_runs"]["rdl@chosen"] if r["world"] == "test"]
    assert doc["dagger_runs"]["rdl@1"] == on_test and len(on_test) == 2
    assert doc["dagger_targets"]["controller"] == "rdl"
    assert "## Beyond the paper: DAgger" in report
    assert (out / doc["figures"]["rdl-dagger"]).read_bytes()[:4] == b"\x89PNG"

    again = subprocess.run(
        [sys.executable, "-m", "rdlnav.cli", "reproduce", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert again.returncode == 2 and "is not empty" in again.stderr
