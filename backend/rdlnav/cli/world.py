"""`rdlnav world`: write a generated world's file, or check a world file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rdlnav.cli.args import WORLD_HELP, fail
from rdlnav.world.generate import MAX_SEED

__all__ = ["register"]


def _seed(text: str) -> int:
    """An argparse type: a world seed, as in the name gen:SEED."""
    from rdlnav.world import GENERATED_PREFIX, WorldFileError, generated_seed

    try:
        seed = generated_seed(GENERATED_PREFIX + text)
    except WorldFileError:
        raise argparse.ArgumentTypeError(
            f"a world seed is a whole number from 0 to {MAX_SEED}, got {text!r}"
        ) from None
    assert seed is not None
    return seed


def register(sub: argparse._SubParsersAction) -> None:
    """Add `world generate` and `world check`."""
    world = sub.add_parser("world", help="generate or check world files")
    commands = world.add_subparsers(dest="world_command", required=True)
    gen = commands.add_parser(
        "generate", help="write the world file of generated world gen:SEED"
    )
    gen.add_argument("--seed", type=_seed, required=True, help=f"0 to {MAX_SEED}")
    gen.add_argument("--out", type=Path, default=None, help="file to write (default stdout)")
    gen.set_defaults(func=_generate)
    check = commands.add_parser("check", help="validate a world and summarise it")
    check.add_argument("world", help=WORLD_HELP)
    check.set_defaults(func=_check)


def _generate(args: argparse.Namespace) -> int:
    from rdlnav.world import generate_world, world_toml

    text = world_toml(generate_world(args.seed))
    if args.out is None:
        sys.stdout.write(text)
        return 0
    try:
        args.out.write_text(text, encoding="utf-8")
    except OSError as e:
        return fail(f"cannot write {args.out}: {e}")
    print(f"wrote {args.out}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from rdlnav.world import load_world, world_problems

    world = load_world(args.world)
    t = world.spec.terrain
    print(
        f"{world.path}: world {world.spec.name!r}, route {world.route.length:.1f} m, "
        f"{len(t.pits)} pits, {len(t.holes)} holes, {len(t.hills)} hills, "
        f"{len(world.spec.starts)} start poses"
    )
    problems = world_problems(world.spec)
    for problem in problems:
        print(f"{world.path}: {problem}")
    return 1 if problems else 0
