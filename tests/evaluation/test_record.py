"""The evaluation record: the results.json it writes and its public form, key for key."""

from __future__ import annotations

from rdlnav.evaluation.record import EvalConfig, evaluation_record, public
from rdlnav.sim.failures import FAILURE_KEYS


def _run(i: int, falls: int) -> dict:
    failures = dict.fromkeys(FAILURE_KEYS, 0) | {"falling": falls}
    return {
        "steps": 10,
        "distance_m": 2.0,
        "failures": failures,
        "run": i,
        "start": i,
        "seed": i,
        "pits_met": 1,
        "events": [{"step": 3, "kind": "falling", "x": 0.0, "y": 0.0}],
        "path": [[0.0, 0.0]],
    }


def test_an_evaluation_document_keeps_its_keys_in_order() -> None:
    record = evaluation_record(
        eval_id="expert-tiny-s0-2x10",
        model="expert",
        controller="expert",
        world="tiny",
        group=None,
        config=EvalConfig(runs=2, steps=10, seed=0),
        runs=[_run(0, 1), _run(1, 3)],
        wall_s=1.5,
        path="/tmp/ev",
    )
    doc = record.as_dict()
    keys = "id model controller world group config runs mean std ci seeds created_at wall_s"
    assert list(doc) == keys.split()
    assert doc["config"] == {"runs": 2, "steps": 10, "seed": 0, "mode": None, "starts": None}
    assert doc["mean"]["failures"]["falling"] == 2.0 and doc["std"]["pits_met"] == 0.0
    assert doc["ci"]["failures"]["falling"] == [1.0, 3.0] and doc["seeds"] == 2
    shown = record.public()
    assert list(shown) == [*(k for k in doc if k != "runs"), "path", "runs"]
    assert shown["path"] == "/tmp/ev" and "events" not in shown["runs"][0]
    assert "path" not in shown["runs"][0] and shown == public(doc | {"path": "/tmp/ev"})


def test_a_pooled_evaluation_names_its_models_and_has_no_wall_time() -> None:
    record = evaluation_record(
        eval_id="reproduce-x-rdl",
        model="rdl x2 seeds",
        models=["rdl-a", "rdl-b"],
        controller="rdl",
        world="test",
        group="reproduce-x",
        config=EvalConfig(runs=2, steps=10, seed=0),
        runs=[_run(0, 0), _run(1, 0)],
    )
    doc = record.as_dict()
    assert list(doc)[:3] == ["id", "model", "models"] and "wall_s" not in doc
    assert record.public() == public(doc)


def test_an_evaluation_on_several_worlds_names_them() -> None:
    runs = [_run(0, 1) | {"world": "a"}, _run(1, 3) | {"world": "b"}]
    record = evaluation_record(
        eval_id="expert-a+b-s0-1x10",
        model="expert",
        controller="expert",
        world="a+b",
        worlds=["a", "b"],
        group=None,
        config=EvalConfig(runs=1, steps=10, seed=0),
        runs=runs,
    )
    doc = record.as_dict()
    assert list(doc)[2:6] == ["controller", "world", "worlds", "group"]
    assert doc["worlds"] == ["a", "b"] and [r["world"] for r in doc["runs"]] == ["a", "b"]
