"""`rdlnav bench`: simulation, rendering, recording and training speed."""

from __future__ import annotations

import argparse

from rdlnav.cli.args import add_json, add_world, positive_int

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `bench` command."""
    bench = sub.add_parser("bench", help="measure simulation, rendering and recording speed")
    add_world(bench)
    bench.add_argument("--steps", type=positive_int, default=150)
    bench.add_argument(
        "--learning-frames",
        type=int,
        default=5640,
        help="noisy-expert frames for the training benchmark (0 skips it)",
    )
    bench.add_argument(
        "--soak",
        type=float,
        default=0,
        metavar="SECONDS",
        help="instead: 10 watching tabs and a driver for SECONDS (RELIABILITY.md uses 300)",
    )
    add_json(bench)
    bench.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    from rdlnav.bench import run_benchmarks

    return run_benchmarks(
        world=args.world,
        steps=args.steps,
        as_json=args.json,
        learning_frames=args.learning_frames,
        soak_s=args.soak,
    )
