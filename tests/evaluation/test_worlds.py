"""Several worlds: runs split by world and pooled, the report's per-world and DAgger sections,
and an evaluation over two worlds end to end."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from rdlnav.evaluation import EvalError, evaluate, list_evaluations, pool_runs
from rdlnav.evaluation.report import render_report
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.worlds import POOLED, summarize_by_world, tables_by_world
from rdlnav.sim.failures import FAILURE_KEYS
from rdlnav.world import load_world_spec
from tests.conftest import TINY_WORLD, write_world

REPO = Path(__file__).resolve().parents[2]
# The committed reproduction's Table I part (its DAgger stage and figures left out: added
# where a test needs them).
_DOC = json.loads((REPO / "docs" / "reproduction" / "results.json").read_text())
COMMITTED = {k: v for k, v in _DOC.items() if not k.startswith("dagger")} | {
    "figures": {k: v for k, v in _DOC["figures"].items() if not k.endswith("-dagger")}
}
TEST_SPEC = load_world_spec(REPO / "worlds" / "test.toml")


def _run(seed: int, falls: int, world: str | None = None) -> dict[str, Any]:
    run = {"seed": seed, "failures": dict.fromkeys(FAILURE_KEYS, 0) | {"falling": falls}}
    return run if world is None else run | {"world": world}


def test_runs_are_summarised_per_world_and_pooled_over_seeds() -> None:
    runs = [_run(0, 2), _run(1, 4), _run(0, 6, "b"), _run(1, 10, "b")]
    s = summarize_by_world(runs, default_world="a")
    assert list(s) == ["a", "b", POOLED]
    assert s["a"]["mean"]["failures"]["falling"] == 3.0
    assert s["b"]["mean"]["failures"]["falling"] == 8.0
    # Pooled: seed 0's runs average to 4, seed 1's to 7: two seeds, not four runs.
    assert s[POOLED]["seeds"] == 2 and s[POOLED]["mean"]["failures"]["falling"] == 5.5
    assert s[POOLED]["ci"]["failures"]["falling"] == [4.0, 7.0]
    tables = tables_by_world({"rdl": runs}, default_world="a")
    assert list(tables) == ["a", "b", POOLED] and tables["b"]["table"]["runs"] == {"rdl": 2}
    with pytest.raises(ValueError, match="may not be named 'pooled'"):
        summarize_by_world([_run(0, 1, POOLED)], default_world="a")


def _two_worlds(doc: dict[str, Any]) -> dict[str, Any]:
    """The committed results with a second world whose every run falls once more."""
    doc = copy.deepcopy(doc)
    for entry in doc["controllers"].values():
        other = []
        for r in entry["runs"]:
            f = r["failures"] | {"falling": r["failures"]["falling"] + 1}
            other.append(r | {"world": "other", "failures": f, "events": []})
        entry["runs"] += other
    return doc


def test_the_report_gives_table_one_on_the_test_world_and_every_world_pooled() -> None:
    doc = _two_worlds(COMMITTED)
    report = render_report(doc, TEST_SPEC)
    one = render_report(COMMITTED, TEST_SPEC)
    table_one = one.split("## Table I")[1].split("## The claim")[0]
    assert table_one in report, "Table I is the Test world's runs alone"
    assert "## Per world" in report and "## Per world" not in one
    # The other world adds one fall to every run: +1 there, +0.5 pooled, spread unchanged.
    assert (
        "| Basic SDL | 7.5 ± 1.0 [6.6, 8.2] | 8.5 ± 1.0 [7.6, 9.2] "
        "| 8.0 ± 1.0 [7.1, 8.7] |"
    ) in report
    assert "| falls (events per run) |" not in report
    assert "| Falling and losing balance (events per run) | test (Test) | other |" in report
    assert "| RDL falls less than Basic SDL beyond the spread | NO (p = 0.214) |" in report
    assert "| controller | world | run |" in report and "| Basic SDL | other | 0 |" in report


def test_the_report_renders_dagger_rounds_when_the_results_have_them() -> None:
    rdl = COMMITTED["controllers"]["rdl"]["runs"]
    better = [r | {"failures": r["failures"] | {"falling": 0}} for r in rdl]
    rounds = [
        {"controller": "rdl", "round": 0, "frames_added": 0, "takeover_share": 0.25,
         "worlds": {"test": summarize(rdl)}},
        {"controller": "rdl", "round": 1, "frames_added": 470, "takeover_share": 0.1,
         "val": [{"falling": 1, "too_far_wall": 30}, {"falling": 2, "too_far_wall": 41}],
         "worlds": {"test": summarize(better), "other": summarize(better)}},
        {"controller": "rdl", "round": "chosen", "rounds": [1, 1], "frames_added": 470,
         "takeover_share": None, "worlds": {"test": summarize(better)}},
    ]  # fmt: skip
    report = render_report(COMMITTED | {"dagger": rounds}, TEST_SPEC)
    assert "## Beyond the paper: DAgger" in report
    head = "| round | frames added | takeover share | Train validation: falls / too far"
    assert head + " | test: falling and " in report
    assert "| RDL | 0 | 0 | 25% | – | 6.3 ± 1.5 [5.1, 7.5] | 1.1 ± 2.5 [0.0, 3.3] | – |" in report
    assert "| RDL | 1 | 470 | 10% | 1.5 / 36 | 0.0 ± 0.0 [0.0, 0.0] | 1.1 ± 2.5" in report
    assert "| RDL | best on validation (1, 1) | 470 | – | – | 0.0 ± 0.0" in report
    assert "DAgger" not in render_report(COMMITTED, TEST_SPEC)


@pytest.fixture(scope="module")
def two_worlds(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """Two tiny worlds, `tiny` and `tiny2`, in one folder."""
    tmp = tmp_path_factory.mktemp("worlds")
    tiny = write_world(tmp)
    tiny2 = tmp / "tiny2.toml"
    tiny2.write_text(TINY_WORLD.format(extra_terrain="").replace('"tiny"', '"tiny2"'))
    return tmp, tiny, tiny2


def test_an_evaluation_over_two_worlds_keeps_each_runs_world(
    two_worlds: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    folder, tiny, tiny2 = two_worlds
    kw: dict[str, Any] = {"models_dir": tmp_path / "m", "worlds_dir": folder, "steps": 15}
    record = evaluate("expert", ["tiny", str(tiny2)], starts=[0, 2], workers=1, **kw)
    assert record.id == "expert-tiny+tiny2-at0_2-x15" and record.worlds == ["tiny", "tiny2"]
    assert [(r["world"], r["start"]) for r in record.runs] == [
        ("tiny", 0), ("tiny", 2), ("tiny2", 0), ("tiny2", 2)
    ]  # fmt: skip
    assert len({r["seed"] for r in record.runs}) == 4, "every run a seed of its own"
    out = Path(record.path)
    assert (out / "trajectories.png").is_file() and (out / "trajectories-tiny2.png").is_file()
    evs = tmp_path / "m" / "evaluations"
    assert [e["id"] for e in list_evaluations(evs, world="tiny2")] == [record.id]
    assert len(pool_runs(list_evaluations(evs), world="tiny2")["expert"]) == 2
    with pytest.raises(EvalError, match="a world is named twice"):
        evaluate("expert", ["tiny", str(tiny)], **kw)
    with pytest.raises(EvalError, match="start poses are indices from 0"):
        evaluate("expert", "tiny", starts=[0, -1], **kw)


def test_the_page_api_shows_a_world_of_a_two_world_evaluation(
    app_client: TestClient, two_worlds: tuple[Path, Path, Path]
) -> None:
    folder, _, tiny2 = two_worlds
    models = Path(app_client.app.state.models_dir)  # type: ignore[attr-defined]
    evaluate("expert", ["tiny", str(tiny2)], runs=1, steps=10, workers=1,
             models_dir=models, worlds_dir=folder)  # fmt: skip
    t = app_client.get("/api/evaluations/table", params={"world": "tiny2"}).json()
    assert t["table"]["runs"] == {"expert": 1}
    assert list(t["per_world"]) == ["tiny", "tiny2", POOLED]
    assert t["per_world"][POOLED]["table"]["runs"] == {"expert": 2}
    url = t["figures"][0]["url"]
    assert url.endswith("figure.png?world=tiny2")
    png = app_client.get(url)
    assert png.status_code == 200 and png.content[:4] == b"\x89PNG"
    assert app_client.get(url.replace("tiny2", "nowhere")).status_code == 404
    assert t["leaderboard"][0]["runs"] == 1


def test_the_cli_refuses_bad_worlds_and_start_poses(capsys: pytest.CaptureFixture[str]) -> None:
    from rdlnav.cli import main

    for argv, message in (
        (["--starts", "0,-1"], "start poses are indices from 0: '0,-1'"),
        (["--starts", "0,a"], "start poses are integers: '0,a'"),
        (["--worlds", "test,,train"], "an empty world name in 'test,,train'"),
    ):
        with pytest.raises(SystemExit) as stop:
            main(["eval", "--model", "expert", *argv])
        assert stop.value.code == 2 and message in capsys.readouterr().err
    assert main(["eval", "--model", "expert", "--worlds", "test,test"]) == 2
    assert "a world is named twice: test, test" in capsys.readouterr().err
