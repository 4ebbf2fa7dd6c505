"""`rdlnav dagger`: learning from the expert's takeovers, round by round, on the Train world
(or on several worlds in turn)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rdlnav.cli.args import (
    WORLD_HELP,
    add_db,
    add_json,
    database,
    positive_int,
    start_poses,
    world_names,
)
from rdlnav.cli.progress import Progress
from rdlnav.learning.kinds import CONTROLLER_KINDS, METHOD

__all__ = ["register"]

_CFG_ARGS = (
    "rounds",
    "frames_per_round",
    "mode",
    "seed",
    "world",
    "episode_steps",
    "epochs",
    "val_steps",
    "run",
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `dagger` command."""
    p = sub.add_parser(
        "dagger",
        help="retrain a model on the expert's takeovers while it drives (DAgger)",
        description="Round r: the model drives the Train world (or the r-th of --worlds) "
        "watched by the expert, the "
        "takeovers (gated) or every frame (all) are recorded with the expert's labels, the "
        "model is retrained on the demonstrations plus them and evaluated alone from the "
        "validation start poses of the validation worlds (default: the drive world).",
    )
    p.add_argument("--controller", choices=CONTROLLER_KINDS, default=METHOD)
    # Unset values take DaggerCfg's defaults (3 rounds of 940 steps, gated, seed 0, train).
    p.add_argument("--rounds", type=positive_int, default=None)
    p.add_argument(
        "--frames-per-round", type=positive_int, default=None, help="steps driven each round"
    )
    p.add_argument(
        "--mode",
        choices=("gated", "all"),
        default=None,
        help="gated: the expert takes over where the model is about to fail; "
        "all: plain DAgger, the expert labels every frame the model visits",
    )
    p.add_argument("--seed", type=int, default=None)
    drive = p.add_mutually_exclusive_group()
    drive.add_argument("--world", default=None, help=f"the world the rounds drive: {WORLD_HELP}")
    drive.add_argument(
        "--worlds",
        type=world_names,
        default=None,
        help="several drive worlds, comma-separated (train,gen:201): round r drives the r-th, "
        "in turn (replaces --world)",
    )
    p.add_argument(
        "--val-worlds",
        type=world_names,
        default=None,
        help="the worlds every round is validated on, comma-separated (default: the first "
        "drive world)",
    )
    p.add_argument(
        "--val-starts",
        type=start_poses,
        default=None,
        help="validation start poses, comma-separated (default 1,3,5): one run from each on "
        "every validation world",
    )
    p.add_argument("--episode-steps", type=positive_int, default=None)
    p.add_argument("--epochs", type=positive_int, default=None, help="the controller's epochs")
    p.add_argument("--val-steps", type=positive_int, default=None, help="each validation run's")
    p.add_argument(
        "--base-model", default=None, help="the model round 1 drives (default: trained now)"
    )
    p.add_argument("--demos", default="tag=demo", help="selector of the demonstrations")
    p.add_argument("--run", default=None, help="the loop's name: its episodes get dagger:RUN")
    add_db(p)
    add_json(p)
    p.set_defaults(func=_dagger)


def _dagger(args: argparse.Namespace) -> int:
    from rdlnav.learning.dagger import DaggerCfg, chosen_round, run_dagger, summary_line
    from rdlnav.settings import get_settings

    given = {k: getattr(args, k) for k in _CFG_ARGS if getattr(args, k) is not None}
    if args.worlds:
        given |= {"world": args.worlds[0], "more_worlds": tuple(args.worlds[1:])}
    if args.val_worlds:
        given["val_worlds"] = tuple(args.val_worlds)
    if args.val_starts:
        given["val_starts"] = tuple(args.val_starts)
    cfg = DaggerCfg(controller=args.controller, **given)
    settings = get_settings()
    bar = Progress("dagger", cfg.rounds + 1, unit="rounds")

    def on_round(row: dict[str, Any]) -> None:
        bar.update(row["round"] + 1)

    try:
        rounds = run_dagger(
            cfg,
            db=database(args),
            models_dir=settings.models_dir,
            worlds_dir=settings.worlds_dir,
            base_model=args.base_model,
            demos=args.demos,
            log=lambda line: bar.write(f"dagger: {line}") if bar.bar else _line(line),
            on_round=on_round,
        )
    finally:
        bar.close()
    chosen = chosen_round(rounds)
    if args.json:
        print(json.dumps({"config": cfg.as_dict(), "rounds": rounds, "chosen_round": chosen}))
    else:
        for row in rounds:
            print(summary_line(row))
        model = rounds[chosen]["model_id"]
        print(f"best on validation: round {chosen} ({model}), the loop's model")
    return 0


def _line(text: str) -> None:
    print(f"dagger: {text}", file=sys.stderr, flush=True)
