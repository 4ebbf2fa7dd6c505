"""The targets for RDL after DAgger: each check holds exactly where its numbers say so."""

from __future__ import annotations

from rdlnav.evaluation.targets import dagger_targets, targets_section

KEYS = ("falling", "too_near_wall", "lost_trajectory", "too_far_wall", "no_visible_trajectory")


def _run(world: str, seed: int, **counts: int) -> dict:
    return {"world": world, "seed": seed, "failures": dict.fromkeys(KEYS, 0) | counts}


def _doc(test_falls: list[int], gen_falls: list[int], *, added: int = 900) -> dict:
    test = [_run("test", s, falling=f, too_far_wall=100) for s, f in enumerate(test_falls)]
    gen = [_run("gen:1", s, falling=f) for s, f in enumerate(gen_falls)]
    rounds = [{"round": r, "frames_total_added": added * r // 2} for r in range(3)]
    loop = {"controller": "rdl", "rounds": [*rounds, {"round": 3, "frames_total_added": 0}]}
    worst = [_run("test", s, falling=9) for s in range(len(test_falls))]
    return {
        "config": {"test_world": "test"},
        "generated_world_names": ["gen:1"],
        "data": {"demo_frames": 5640},
        "controllers": {"expert": {"runs": [_run("test", 0, too_far_wall=60)]}},
        "dagger_loops": [loop | {"chosen": 2}],  # round 2 validated best: the loop's model
        "dagger_runs": {"rdl@chosen": test + gen, "rdl@3": worst},
    }


def test_a_good_result_meets_every_target() -> None:
    t = dagger_targets(_doc([0, 1, 2, 1, 1], [1, 2, 1, 1, 2]))
    assert t["holds"] and len(t["checks"]) == 7
    lines = targets_section(t)
    assert "| Test: falls at most 1 a run | yes | 1.00 a run (seeds: 0, 1, 2, 1, 1) |" in lines
    assert t["chosen"] == [2] and any("(rounds 2 for seeds in order)" in ln for ln in lines)


def test_each_target_fails_on_its_own_numbers() -> None:
    checks = {c["check"]: c for c in dagger_targets(_doc([0, 4, 0, 0, 0], [2, 2, 1]))["checks"]}
    assert checks["Test: falls at most 1 a run"]["holds"]  # 0.8
    assert not checks["Test: the seeds' falls within a range of 3"]["holds"]  # range 4
    assert not checks["generated worlds pooled: falls at most 1.5 a run"]["holds"]  # 1.67
    far = checks["Test: too far from the wall under 2x the expert's"]
    assert far["holds"] and "100 steps a run against the expert's 60" in far["detail"]
    budget = dagger_targets(_doc([0], [0], added=2821))["checks"][-1]
    assert not budget["holds"] and "2821 frames" in budget["detail"]


def test_no_loops_no_targets() -> None:
    doc = _doc([0], [0])
    doc["dagger_loops"] = []
    assert dagger_targets(doc) is None and targets_section(None) == []
