"""`rdlnav run` and `rdlnav collect`: headless drives, printed or recorded."""

from __future__ import annotations

import argparse
import json
import time
from typing import TYPE_CHECKING, Any

from rdlnav.cli.args import add_db, add_drive_args, database
from rdlnav.cli.progress import Progress

if TYPE_CHECKING:
    from rdlnav.collect import DriveResult
    from rdlnav.data import Recorder
    from rdlnav.world import BuiltWorld

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `run` and `collect` commands."""
    run = sub.add_parser("run", help="drive headless and print the failure table")
    add_drive_args(run, steps=1800)
    run.set_defaults(func=_run)
    collect = sub.add_parser("collect", help="drive headless and record episodes into the database")
    add_drive_args(collect, steps=600)
    add_db(collect)
    collect.add_argument("--operator", default=None)
    collect.add_argument(
        "--label",
        choices=("applied", "clean"),
        default="applied",
        help="expert only: label frames with the command applied (mistakes "
        "included, like a person's), or with the clean expert's intention "
        "while the noise still steers the robot (recoveries, clean labels)",
    )
    collect.add_argument("--tag", action="append", help="a tag for the episodes (repeatable)")
    collect.set_defaults(func=_collect)


def _failure_table(failures: dict[str, int], steps: int) -> str:
    width = max(len(k) for k in failures)
    lines = [f"{'failure':<{width}}  {'count':>6}  {'per 100 steps':>13}"]
    for key, n in failures.items():
        lines.append(f"{key:<{width}}  {n:>6}  {100 * n / max(steps, 1):>13.1f}")
    return "\n".join(lines)


def _drive(
    args: argparse.Namespace,
    world: BuiltWorld,
    *,
    recorder: Recorder | None = None,
    operator: str | None = None,
    tags: list[str] | None = None,
    clean_labels: bool = False,
) -> tuple[DriveResult, float]:
    """Drive `args.steps` steps with `args.driver`; the drive and its wall-clock seconds."""
    from rdlnav.collect import drive_episodes
    from rdlnav.learning.drivers import make_controller
    from rdlnav.settings import get_settings

    models_dir = get_settings().models_dir
    progress = Progress(args.command, args.steps)
    t0 = time.perf_counter()
    drive = drive_episodes(
        world,
        lambda k: make_controller(
            args.driver,
            world,
            models_dir=models_dir,
            seed=args.seed + k,
            noise=args.noise,
            mode=args.mode,
        ),
        steps=args.steps,
        episode_steps=args.episode_steps,
        start=args.start,
        recorder=recorder,
        episode_info={
            "world": world.spec.name,
            "driver": args.driver,
            "operator": operator,
            "tags": tags or [],
        },
        clean_labels=clean_labels,
        on_step=progress.update,
    )
    return drive, time.perf_counter() - t0


def _run(args: argparse.Namespace) -> int:
    from rdlnav.world import load_world

    drive, wall_s = _drive(args, load_world(args.world))
    out: dict[str, Any] = drive.totals.as_dict() | {"wall_s": round(wall_s, 3)}
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"{out['steps']} steps, {out['distance_m']:.1f} m, {out['sim_s']:.0f} s simulated "
        f"in {wall_s:.1f} s ({out['sim_s'] / wall_s:.1f}x real time)"
    )
    print(_failure_table(out["failures"], out["steps"]))
    return 0


def _collect(args: argparse.Namespace) -> int:
    from rdlnav.data import Recorder, make_engine, mark_interrupted
    from rdlnav.world import load_world

    world = load_world(args.world)
    db = database(args)
    engine = make_engine(db)
    mark_interrupted(engine)
    drive, _ = _drive(
        args,
        world,
        recorder=Recorder(engine),
        operator=args.operator,
        tags=args.tag,
        clean_labels=args.label == "clean" and args.driver == "expert",
    )
    episodes = drive.episodes
    print(
        f"recorded {sum(e['frames'] for e in episodes)} frames in {len(episodes)} "
        f"episode(s) into {db}"
    )
    if args.json:
        print(json.dumps({"db": str(db), "episodes": episodes}))
    else:
        totals = drive.totals.as_dict()
        print(_failure_table(totals["failures"], totals["steps"]))
    return 0
