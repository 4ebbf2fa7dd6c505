"""The `rdlnav` command: the server, headless drives, data collection, training, evaluation,
the reproduction of Table I and benchmarks."""

from __future__ import annotations

import argparse
import sys

from rdlnav.cli import bench, dagger, drive, evaluate, export, serve, train, world
from rdlnav.cli.args import fail

__all__ = ["main"]

EXIT_GL_UNAVAILABLE = 1
EXIT_INTERRUPTED = 130


def _build_parser() -> argparse.ArgumentParser:
    """The parser of every command; each sets `func`, the function that runs it."""
    p = argparse.ArgumentParser(prog="rdlnav", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    for command in (drive, serve, train, dagger, export, evaluate, bench, world):
        command.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `rdlnav` console script."""
    args = _build_parser().parse_args(argv)
    from rdlnav._gl import GLUnavailableError
    from rdlnav.evaluation import EvalError
    from rdlnav.learning import DatasetError, ModelError
    from rdlnav.world import WorldFileError

    try:
        return args.func(args)
    except (WorldFileError, ModelError, DatasetError, EvalError) as e:
        return fail(e)
    except GLUnavailableError as e:
        print(f"rdlnav: error: {e}", file=sys.stderr)
        return EXIT_GL_UNAVAILABLE
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
