"""Arguments the commands share, and the one rule for which database a command uses."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import get_args

from rdlnav.control import OutputMode
from rdlnav.learning.drivers import DriverError, parse_driver
from rdlnav.settings import get_settings

__all__ = [
    "EXIT_BAD_INPUT",
    "WORLD_HELP",
    "add_db",
    "add_drive_args",
    "add_json",
    "add_mode",
    "add_world",
    "database",
    "driver",
    "fail",
    "positive_int",
    "start_poses",
    "world_names",
]

EXIT_BAD_INPUT = 2
DB_HELP = "SQLite file or database URL (default RDLNAV_DATABASE_URL, else datasets/rdlnav.db)"
WORLD_HELP = "a world name in worlds/ (train, test), gen:N (generated world N) or a world file"


def world_names(text: str) -> list[str]:
    """An argparse type: comma-separated world names or files, none empty."""
    names = [t.strip() for t in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"an empty world name in {text!r}")
    return names


def start_poses(text: str) -> list[int]:
    """An argparse type: comma-separated start pose indices (0 or more)."""
    try:
        starts = [int(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"start poses are integers: {text!r}") from None
    if any(s < 0 for s in starts):
        raise argparse.ArgumentTypeError(f"start poses are indices from 0: {text!r}")
    return starts


def positive_int(text: str) -> int:
    """An argparse type: an integer above zero."""
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def driver(text: str) -> str:
    """An argparse type: a driver that runs headless (expert, random or model:ID|PATH)."""
    try:
        return parse_driver(text, keyboard=False)
    except DriverError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_world(p: argparse.ArgumentParser, default: str = "train") -> None:
    """--world: a world name or file."""
    p.add_argument("--world", default=default, help=WORLD_HELP)


def add_db(p: argparse.ArgumentParser) -> None:
    """--db: the database; `database(args)` resolves it."""
    p.add_argument("--db", default=None, help=DB_HELP)


def add_json(p: argparse.ArgumentParser) -> None:
    """--json: the last line of stdout is JSON."""
    p.add_argument("--json", action="store_true", help="last line of stdout is JSON")


def add_mode(p: argparse.ArgumentParser, help_text: str | None = None) -> None:
    """--mode: how a model's output becomes a command (default: the model's own setting)."""
    p.add_argument("--mode", choices=get_args(OutputMode), default=None, help=help_text)


def add_drive_args(p: argparse.ArgumentParser, *, steps: int) -> None:
    """The arguments of a headless drive: world, driver, steps, seed, start pose, noise."""
    add_world(p)
    p.add_argument(
        "--driver",
        type=driver,
        default="expert",
        help="expert, random, or model:ID|PATH (a trained model)",
    )
    add_mode(
        p,
        "models only: snap the output to the nearest command, or apply it "
        "as it is within [-20, +30] (default: the model's own setting)",
    )
    p.add_argument("--steps", type=positive_int, default=steps)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--start", type=int, default=0, help="index of the first start pose")
    p.add_argument(
        "--noise",
        type=float,
        default=0.0,
        help="expert only: human-like mistakes, 0 (none) to 1",
    )
    p.add_argument(
        "--episode-steps",
        type=positive_int,
        default=None,
        help="split the drive into episodes of this many steps",
    )
    add_json(p)


def database(args: argparse.Namespace) -> str | Path:
    """The database a command uses: --db, else RDLNAV_DATABASE_URL, else datasets/rdlnav.db."""
    settings = get_settings()
    return args.db or settings.database_url or settings.default_db_path


def fail(message: object) -> int:
    """Print `rdlnav: error: message` on stderr; the exit code of bad input."""
    print(f"rdlnav: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT
