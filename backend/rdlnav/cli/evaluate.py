"""`rdlnav eval` and `rdlnav reproduce`: Table I counts for one controller, or the paper's
experiment end to end."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rdlnav.cli.args import (
    add_json,
    add_mode,
    add_world,
    fail,
    positive_int,
    start_poses,
    world_names,
)
from rdlnav.cli.progress import Progress, StageBars

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `eval` and `reproduce` commands."""
    ev = sub.add_parser("eval", help="evaluate a controller: N runs, Table I counts, figure")
    ev.add_argument("--model", required=True, help="expert, a model id, or a model folder")
    add_world(ev, default="test")
    ev.add_argument(
        "--worlds",
        type=world_names,
        default=None,
        help="several worlds, comma-separated (test,gen:101): the runs on each (replaces --world)",
    )
    ev.add_argument("--runs", type=positive_int, default=5, help="runs per world")
    ev.add_argument("--steps", type=positive_int, default=1800)
    ev.add_argument("--seed", type=int, default=0, help="run i starts at start pose seed+i")
    ev.add_argument(
        "--starts",
        type=start_poses,
        default=None,
        help="start poses, comma-separated (0,1): one run from each on every world "
        "(replaces --runs)",
    )
    add_mode(ev)
    ev.add_argument(
        "--workers", type=positive_int, default=None, help="parallel runs (default: one per core)"
    )
    ev.add_argument("--out", default=None, help="folder for results.json and trajectories.png")
    ev.add_argument("--group", default=None, help="a label to compare evaluations by")
    add_json(ev)
    ev.set_defaults(func=_eval)
    rp = sub.add_parser(
        "reproduce",
        help="the paper's experiment end to end: data, 5 seeds per controller, Table I",
    )
    rp.add_argument("--quick", action="store_true", help="a small version (minutes, for CI)")
    rp.add_argument("--out", default=None, help="a new folder (default reproduce/<time>)")
    rp.add_argument("--workers", type=positive_int, default=None, help="default: one per core")
    add_json(rp)
    rp.set_defaults(func=_reproduce)


def _run_line(run: dict[str, Any]) -> str:
    f = run["failures"]
    return (
        f"eval: run {run['run']} ({run['world']}, start {run['start']}): {run['steps']} steps, "
        f"{run['distance_m']:.0f} m, {run['pits_met']} pits met, falls {f['falling']}, "
        f"lost {f['lost_trajectory']}, "
        f"too near {f['too_near_wall']} in {run['wall_s']:.0f} s"
    )


def _run_printer(runs: int) -> Callable[[dict[str, Any]], None]:
    """One line per finished run, and on a terminal a bar over the runs."""
    progress = Progress("eval", runs, unit="runs")
    done = 0

    def on_run(run: dict[str, Any]) -> None:
        nonlocal done
        done += 1
        progress.write(_run_line(run))
        if progress.bar:
            progress.update(done)

    return on_run


def _eval(args: argparse.Namespace) -> int:
    from rdlnav.evaluation import evaluate
    from rdlnav.settings import get_settings

    settings = get_settings()
    worlds = args.worlds or [args.world]
    runs = len(args.starts) if args.starts else args.runs
    record = evaluate(
        args.model,
        worlds,
        models_dir=settings.models_dir,
        worlds_dir=settings.worlds_dir,
        runs=runs,
        steps=args.steps,
        seed=args.seed,
        starts=args.starts,
        mode=args.mode,
        workers=args.workers,
        out_dir=Path(args.out) if args.out else None,
        group=args.group,
        on_run=_run_printer(runs * len(worlds)),
    )
    _print_tables(record)
    print(f"results: {record.path}/results.json, figures: {record.path}/trajectories*.png")
    if args.json:
        print(json.dumps(record.public()))
    return 0


def _print_tables(record: Any) -> None:
    """Table I of the runs on each world, and with several worlds of all of them pooled."""
    from rdlnav.evaluation.table import markdown_table
    from rdlnav.evaluation.worlds import POOLED, tables_by_world

    cfg = record.config
    tables = tables_by_world({record.controller: record.runs}, default_world=record.world)
    for world, t in tables.items():
        if world == POOLED and len(tables) == 2:
            continue  # one world: pooled is that world again
        where = "all worlds pooled" if world == POOLED else world
        runs = t["table"]["runs"][record.controller]
        print(f"{record.controller} {record.model} on {where}: {runs} runs x {cfg.steps} steps")
        print(markdown_table(t["table"]))


def _reproduce_out(args: argparse.Namespace) -> Path:
    """--out, else reproduce/<time>[-quick]."""
    from datetime import datetime

    if args.out:
        return Path(args.out)
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("reproduce") / (stamp + ("-quick" if args.quick else ""))


def _reproduce(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from rdlnav.evaluation.reproduce import FULL, QUICK, reproduce
    from rdlnav.evaluation.table import markdown_table
    from rdlnav.settings import get_settings

    settings = get_settings()
    out = _reproduce_out(args)
    cfg = QUICK if args.quick else FULL
    if args.workers:
        cfg = replace(cfg, workers=args.workers)
    bars = StageBars("reproduce")
    try:
        doc = reproduce(
            cfg,
            out,
            worlds_dir=settings.worlds_dir,
            evaluations_dir=settings.evaluations_dir,
            log=bars.log,
            count=bars.count,
        )
    except FileExistsError as e:
        return fail(e)
    finally:
        bars.close()
    print(markdown_table(doc["table"]))
    claim = doc["claim"]
    for c in claim["checks"]:
        print(f"{'yes' if c['holds'] else 'NO '}  {c['check']}: {c['detail']}")
    print(f"report: {out / 'REPORT.md'}  results: {out / 'results.json'}")
    if args.json:
        print(json.dumps({"out": str(out), "claim": claim, "timings_s": doc["timings_s"]}))
    return 0
