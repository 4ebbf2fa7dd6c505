"""The reproduction's DAgger stage: where each round's model drives, and the report's rows."""

from __future__ import annotations

from pathlib import Path

from rdlnav.evaluation.dagger_stage import (
    CHOSEN,
    GENERATED,
    DaggerPlan,
    _round_specs,
    dagger_rounds,
)
from rdlnav.evaluation.table import EXPERT

PLAN = DaggerPlan(
    controllers=("rdl",),
    rounds=2,
    frames_per_round=10,
    episode_steps=10,
    mode="gated",
    val_starts=(1,),
    val_steps=5,
    eval_steps=7,
    epochs=1,
    test_world="/w/test.toml",
    test_starts=2,
    other_worlds=("gen:1", "gen:2"),
)


def _loop(seed: int, frames: tuple[int, ...], chosen: int | None = None) -> dict:
    rounds = [
        {
            "round": r,
            "model_id": f"m{seed}-{r}",
            "frames_added": f,
            "frames_total_added": sum(frames[: r + 1]),
            "takeover_share": None if r == 0 else 0.1 * r,
            "val": {"runs": [], "falling": r, "too_far_wall": 10 * r},
        }
        for r, f in enumerate(frames)
    ]
    last = len(frames) - 1
    return {"controller": "rdl", "seed": seed, "rounds": rounds, "chosen": chosen or last}


def _run(world: str, seed: int, falls: int) -> dict:
    failures = dict.fromkeys(
        ("falling", "too_near_wall", "lost_trajectory", "too_far_wall", "no_visible_trajectory"), 0
    )
    return {"world": world, "seed": seed, "failures": failures | {"falling": falls}}


def test_each_round_drives_where_the_report_needs_it() -> None:
    loops = [_loop(0, (0, 4, 6)), _loop(1, (0, 5, 5), chosen=1)]
    specs, owners = _round_specs(PLAN, loops, [0, 1], Path("/m"))
    places = [(o, s.model, s.world, s.start) for o, s in zip(owners, specs, strict=True)]
    mine = [p for p in places if p[1].startswith("/m/m1-")]
    one, chosen = ("rdl", 1), ("rdl", CHOSEN)
    assert mine == [
        ((("rdl", 0),), "/m/m1-0", "gen:1", 1),  # round 0 on Test is Table I's runs
        ((("rdl", 0),), "/m/m1-0", "gen:2", 1),
        ((one, chosen), "/m/m1-1", "/w/test.toml", 1),  # the chosen round counts twice
        ((chosen,), "/m/m1-1", "/w/test.toml", 3),  # Table I's second pose: the chosen only
        ((chosen,), "/m/m1-1", "gen:1", 1),  # other worlds: the chosen row only
        ((chosen,), "/m/m1-1", "gen:2", 1),
        ((("rdl", 2),), "/m/m1-2", "/w/test.toml", 1),  # a round not chosen: Test only
    ]
    last = [p for p in places if p[1].startswith("/m/m0-2")]  # seed 0 chose its last round
    assert [(p[2], p[3]) for p in last] == [("/w/test.toml", 0), ("/w/test.toml", 2)] + [
        ("gen:1", 0),
        ("gen:2", 0),
    ]
    expert = [p for p in places if p[0] == ((EXPERT, 0),)]
    assert [(p[2], p[3]) for p in expert] == [(w, s) for s in (0, 1) for w in ("gen:1", "gen:2")]
    assert all(s.steps == 7 and s.index == s.seed for s in specs)


def test_rows_average_the_seeds_and_pool_the_generated_worlds() -> None:
    loops = [_loop(0, (0, 4)), _loop(1, (0, 6))]
    runs = {
        ("rdl", 0): [_run("gen:1", 0, 2), _run("gen:2", 0, 4), _run("gen:1", 1, 0)],
        ("rdl", 1): [_run("test", 0, 1), _run("test", 1, 3), _run("gen:1", 0, 0)],
        ("rdl", CHOSEN): [_run("test", 0, 1), _run("test", 1, 3), _run("test", 1, 5)],
        (EXPERT, 0): [_run("gen:1", 0, 0)],
    }
    table = {"rdl": [_run("test", 0, 5), _run("test", 1, 7)], EXPERT: [_run("test", 0, 0)]}
    rows = dagger_rounds(loops, runs, table, ("gen:1", "gen:2"))
    kinds = [(r["controller"], r["round"]) for r in rows]
    assert kinds == [("rdl", 0), ("rdl", 1), ("rdl", CHOSEN), (EXPERT, None)]
    zero, one, chosen, expert = rows
    # Each seed's chosen round: seed 0's runs average 1, seed 1's (3 + 5) / 2 = 4.
    assert chosen["rounds"] == [1, 1] and chosen["models"] == ["m0-1", "m1-1"]
    assert chosen["frames_added"] == 5.0  # all the frames its rounds added, mean over seeds
    assert chosen["worlds"]["test"]["mean"]["failures"]["falling"] == 2.5
    assert [v["falling"] for v in chosen["val"]] == [1, 1]
    assert zero["worlds"]["test"]["mean"]["failures"]["falling"] == 6.0  # Table I's runs
    # gen:1 and gen:2 pooled: seed 0 has (2 + 4) / 2 = 3, seed 1 has 0; their mean is 1.5.
    assert zero["worlds"][GENERATED]["mean"]["failures"]["falling"] == 1.5
    assert one["frames_added"] == 5.0 and one["takeover_share"] == 0.1
    assert one["models"] == ["m0-1", "m1-1"]
    assert one["worlds"]["test"]["mean"]["failures"]["falling"] == 2.0
    assert set(expert["worlds"]) == {"test", "gen:1", GENERATED}


def test_table_one_seeds_drive_from_their_own_start_poses() -> None:
    from dataclasses import replace

    from rdlnav.evaluation.reproduce import FULL, _specs

    cfg = replace(FULL, seeds=(0, 1, 2), starts_per_seed=2)
    models = [{"path": f"/m/{s}", "seed": s} for s in (0, 1, 2)]
    specs, owners = _specs(cfg, models, Path("/w/test.toml"))
    mine = [(s.model, s.start, s.index) for s in specs if s.model != EXPERT]
    # Seed s from poses s and s + 3: no two seeds share a pose.
    assert mine == [(f"/m/{s}", s + 3 * j, 2 * s + j) for s in (0, 1, 2) for j in (0, 1)]
    assert [s.start for s in specs if s.model == EXPERT] == [0, 3, 1, 4, 2, 5]
    assert owners == [0, 0, 1, 1, 2, 2] + [None] * 6
