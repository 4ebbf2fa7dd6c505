"""`rdlnav export`: recorded episodes with their effective labels, as LeRobot or HDF5."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rdlnav.cli.args import add_db, add_json, database, fail
from rdlnav.cli.progress import Progress

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `export` command."""
    ex = sub.add_parser("export", help="export episodes with their effective labels")
    ex.add_argument("--format", choices=("lerobot", "hdf5"), required=True)
    add_db(ex)
    ex.add_argument("--episodes", default=None, help="episode selector (default all)")
    ex.add_argument("--out", required=True, help="an empty or new folder")
    add_json(ex)
    ex.set_defaults(func=_export)


def _export(args: argparse.Namespace) -> int:
    from rdlnav.data import make_engine
    from rdlnav.data.export import ExportError, export_episodes
    from rdlnav.learning import parse_selector
    from rdlnav.learning.dataset import select_episode_ids

    engine = make_engine(database(args))
    ids = select_episode_ids(engine, parse_selector(args.episodes))
    progress = Progress("export", len(ids), unit="episodes")
    try:
        result = export_episodes(
            engine,
            episode_ids=ids,
            fmt=args.format,
            out=Path(args.out),
            on_episode=lambda done, _total: progress.update(done),
        )
    except (FileExistsError, ExportError) as e:
        return fail(e)
    finally:
        progress.close()
    print(
        f"exported {result.episodes} episodes, {result.frames} frames ({result.format}) "
        f"to {result.path}"
    )
    if args.json:
        print(json.dumps(vars(result)))
    return 0
