"""The reproduction beyond the paper: a DAgger loop from each of the Table I models of the
chosen kinds, then every round's model on the Test world, and round 0's and the loop's chosen
model on generated worlds.

A loop starts from its seed's Table I model (round 0), drives the Train world, retrains on the
demonstrations plus what it recorded, and validates each round on the Train world
(`rdlnav.learning.dagger`). The loop's model ("after DAgger") is its round that validated best
(`chosen_round`); the Test and generated worlds only measure it. Nothing here is chosen by them.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from rdlnav.evaluation.executors import default_workers, run_many
from rdlnav.evaluation.progress import Tell
from rdlnav.evaluation.run import RunSpec
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import EXPERT

__all__ = ["CHOSEN", "GENERATED", "DaggerPlan", "dagger_rounds", "evaluate_rounds", "run_loops"]

Runs = list[dict[str, Any]]
Owner = tuple[str, int | str]  # (kind, round), or (kind, CHOSEN) for each seed's chosen round
GENERATED = "generated (pooled)"  # the generated worlds' runs together
CHOSEN = "chosen"  # the round of each loop that validated best: the loop's model


@dataclass(frozen=True, kw_only=True)
class DaggerPlan:
    """What the stage runs: which kinds, how many rounds of how many driven steps, and where
    each round's model is measured."""

    controllers: tuple[str, ...]
    rounds: int
    frames_per_round: int
    episode_steps: int
    mode: str
    val_starts: tuple[int, ...]
    val_steps: int
    eval_steps: int
    epochs: int | None
    test_world: str  # a world file path
    test_starts: int  # a loop's chosen model's start poses per seed on Test (as Table I's)
    other_worlds: tuple[str, ...]  # generated world names: round 0 and the chosen round


def _loop(
    plan: DaggerPlan, model: dict[str, Any], db: str, models_dir: str, worlds_dir: str
) -> dict[str, Any]:
    """One loop in a worker process (one torch thread: the pool is the parallelism)."""
    import torch

    from rdlnav.learning.dagger import DaggerCfg, chosen_round, run_dagger

    torch.set_num_threads(1)
    cfg = DaggerCfg(
        controller=model["controller"],
        rounds=plan.rounds,
        frames_per_round=plan.frames_per_round,
        mode=plan.mode,
        seed=model["seed"],
        episode_steps=plan.episode_steps,
        epochs=plan.epochs,
        val_starts=plan.val_starts,
        val_steps=plan.val_steps,
    )
    rounds = run_dagger(
        cfg,
        db=Path(db),
        models_dir=Path(models_dir),
        worlds_dir=Path(worlds_dir),
        base_model=model["model_id"],
    )
    return {
        "controller": model["controller"],
        "seed": model["seed"],
        "rounds": rounds,
        "chosen": chosen_round(rounds),
    }


def run_loops(
    plan: DaggerPlan,
    models: Sequence[dict[str, Any]],
    *,
    db: Path,
    models_dir: Path,
    worlds_dir: Path,
    workers: int | None,
    tell: Tell,
) -> list[dict[str, Any]]:
    """One loop per model of the plan's kinds, in a process pool; in the models' order."""
    todo = [m for m in models if m["controller"] in plan.controllers]
    n = workers or default_workers(len(todo))
    tell.log(f"dagger: {len(todo)} loops of {plan.rounds} rounds x {plan.frames_per_round} steps")
    args = (str(db), str(models_dir), str(worlds_dir))
    with ProcessPoolExecutor(max_workers=n, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_loop, plan, m, *args) for m in todo]
        loops = []
        for m, f in zip(todo, futures, strict=True):
            loops.append(f.result())
            last = loops[-1]["rounds"][-1]
            tell.log(
                f"dagger: {m['controller']} seed {m['seed']}: "
                f"+{last['frames_total_added']} frames in {last['round']} rounds; "
                f"best on validation: round {loops[-1]['chosen']}"
            )
            tell.done("dagger", len(loops), len(todo), "loops")
    return loops


def _round_specs(
    plan: DaggerPlan, loops: Sequence[dict[str, Any]], seeds: Sequence[int], models_dir: Path
) -> tuple[list[RunSpec], list[tuple[Owner, ...]]]:
    """Where each round's model drives, seed s from start pose s as in Table I: rounds 1..K on
    the Test world; the loop's chosen round also from Table I's further poses
    s + j * len(seeds), and on every other world, as round 0 and the expert are. Beside each
    spec, the (kind, round) rows it counts for: the chosen round's Test run from pose s counts
    for its round and for (kind, CHOSEN), its other runs for (kind, CHOSEN) alone; the
    expert's are (EXPERT, 0)."""
    specs: list[RunSpec] = []
    owners: list[tuple[Owner, ...]] = []

    def add(model: str, owner: tuple[Owner, ...], seed: int, places: list[tuple[str, int]]) -> None:
        for world, start in places:
            specs.append(
                RunSpec(
                    model=model,
                    world=world,
                    index=seeds.index(seed),
                    start=start,
                    seed=seed,
                    steps=plan.eval_steps,
                )
            )
            owners.append(owner)

    for loop in loops:
        s, kind, chosen = loop["seed"], loop["controller"], loop["chosen"]
        for row in loop["rounds"]:
            r, model = row["round"], str(models_dir / row["model_id"])
            both = ((kind, r), (kind, CHOSEN)) if r == chosen else ((kind, r),)
            if r:
                add(model, both, s, [(plan.test_world, s)])
            if r == chosen:
                more = [(plan.test_world, s + j * len(seeds)) for j in range(1, plan.test_starts)]
                add(model, ((kind, CHOSEN),), s, more)
            # Other worlds: round 0 and the chosen round only, so a round's row never mixes
            # in the seeds that chose it.
            if r == 0 or r == chosen:
                only = ((kind, CHOSEN),) if r == chosen else ((kind, 0),)
                add(model, only, s, [(w, s) for w in plan.other_worlds])
    for s in seeds:
        add(EXPERT, ((EXPERT, 0),), s, [(w, s) for w in plan.other_worlds])
    return specs, owners


def evaluate_rounds(
    plan: DaggerPlan,
    loops: Sequence[dict[str, Any]],
    *,
    seeds: Sequence[int],
    models_dir: Path,
    workers: int | None,
    tell: Tell,
) -> dict[Owner, Runs]:
    """The runs of the rounds' models, by (kind, round) and (kind, CHOSEN), each with its
    model's id."""
    specs, owners = _round_specs(plan, loops, seeds, models_dir)
    tell.log(f"dagger eval: {len(specs)} runs of {plan.eval_steps} steps")
    done = [0]

    def on_done(_r: dict[str, Any]) -> None:
        done[0] += 1
        tell.done("dagger eval", done[0], len(specs))

    results = run_many(specs, workers=workers, on_done=on_done)
    out: dict[Owner, Runs] = {}
    for spec, keys, r in zip(specs, owners, results, strict=True):
        model_id = None if spec.model == EXPERT else Path(spec.model).name
        for key in keys:
            out.setdefault(key, []).append(r | {"model_id": model_id})
    return out


def _mean(values: Sequence[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return round(sum(kept) / len(kept), 4) if kept else None


def _by_world(runs: Runs, other_worlds: Sequence[str]) -> dict[str, Any]:
    """A summary per world, and the generated worlds' runs pooled (`GENERATED`)."""
    by_world: dict[str, Runs] = {}
    for run in runs:
        by_world.setdefault(run["world"], []).append(run)
    out = {w: summarize(rs) for w, rs in by_world.items()}
    generated = [r for r in runs if r["world"] in other_worlds]
    if len(other_worlds) > 1 and generated:
        out[GENERATED] = summarize(generated)
    return out


def dagger_rounds(
    loops: Sequence[dict[str, Any]],
    runs: dict[Owner, Runs],
    table_runs: dict[str, Runs],
    other_worlds: Sequence[str],
) -> list[dict[str, Any]]:
    """One row per (kind, round) for the report: frames added and takeover share (mean over
    seeds), the round's models, their Train-world validation and a summary per world of their
    runs; after a kind's rounds, its chosen row (each seed's best round on validation); then
    the expert's row. Round 0's Test-world runs are the kind's Table I runs (`table_runs`)."""
    rows = []
    for kind in dict.fromkeys(loop["controller"] for loop in loops):
        mine = [loop for loop in loops if loop["controller"] == kind]
        for r in range(len(mine[0]["rounds"])):
            these = (list(table_runs.get(kind, [])) if r == 0 else []) + runs.get((kind, r), [])
            rows.append(_row(kind, r, [loop["rounds"][r] for loop in mine], these, other_worlds))
        got = [loop["rounds"][loop["chosen"]] for loop in mine]
        row = _row(kind, CHOSEN, got, runs.get((kind, CHOSEN), []), other_worlds)
        # A chosen model was trained on every frame of its rounds: those are its frames added.
        row["frames_added"] = row["frames_total_added"]
        rows.append(row | {"rounds": [loop["chosen"] for loop in mine]})
    expert = list(table_runs.get(EXPERT, [])) + runs.get((EXPERT, 0), [])
    if expert:
        rows.append(
            {
                "controller": EXPERT,
                "round": None,
                "frames_added": None,
                "takeover_share": None,
                "worlds": _by_world(expert, other_worlds),
            }
        )
    return rows


def _row(
    kind: str, r: int | str, got: Sequence[dict[str, Any]], runs: Runs, other_worlds: Sequence[str]
) -> dict[str, Any]:
    """A report row of the loops' rounds `got` (one per seed) and their runs."""
    return {
        "controller": kind,
        "round": r,
        "frames_added": _mean([g["frames_added"] for g in got]),
        "frames_total_added": _mean([g["frames_total_added"] for g in got]),
        "takeover_share": _mean([g["takeover_share"] for g in got]),
        "models": [g["model_id"] for g in got],
        "val": [g["val"] for g in got],
        "worlds": _by_world(runs, other_worlds),
    }
