"""`rdlnav train`: a controller trained on recorded episodes, saved in the model registry."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rdlnav.cli.args import add_db, add_json, add_mode, database, positive_int
from rdlnav.learning.kinds import CONTROLLER_KINDS, KINDS

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `train` command."""
    tr = sub.add_parser("train", help="train a controller on recorded episodes")
    tr.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        required=True,
        help="; ".join(f"{k}: {KINDS[k].help}" for k in CONTROLLER_KINDS),
    )
    add_db(tr)
    tr.add_argument(
        "--episodes",
        default=None,
        help="episode selector, e.g. world=train,tag=demo,split=train (default all)",
    )
    tr.add_argument(
        "--ae-episodes",
        default=None,
        help="episodes whose depth grids train the autoencoder (default all)",
    )
    tr.add_argument("--autoencoder", default=None, help="reuse this autoencoder id")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument(
        "--epochs", type=positive_int, default=None, help="override the controller's epochs"
    )
    tr.add_argument(
        "--ae-epochs", type=positive_int, default=None, help="override the autoencoder's epochs"
    )
    add_mode(tr, "how the model's output becomes a command when it drives")
    add_json(tr)
    tr.set_defaults(func=_train)


def _print_progress(event: dict[str, Any]) -> None:
    if "log" in event:
        print(f"train: {event['log']}", file=sys.stderr, flush=True)
    elif "epoch" in event:
        val = f", val {event['val_loss']:.4g}" if event.get("val_loss") is not None else ""
        print(
            f"train: {event['phase']} epoch {event['epoch']}/{event['epochs']}: loss "
            f"{event['loss']:.4g}{val}",
            file=sys.stderr,
            flush=True,
        )


def _train(args: argparse.Namespace) -> int:
    from rdlnav.data import make_engine
    from rdlnav.learning import TrainCfg, train
    from rdlnav.settings import get_settings

    cfg = TrainCfg.from_params(
        {
            "controller": args.controller,
            "episodes": args.episodes,
            "seed": args.seed,
            "autoencoder_id": args.autoencoder,
            "autoencoder_episodes": args.ae_episodes,
            "output_mode": args.mode,
            "epochs": args.epochs,
            "autoencoder_epochs": args.ae_epochs,
        }
    )
    engine = make_engine(database(args))
    models_dir = get_settings().models_dir
    record = train(cfg, engine=engine, models_dir=models_dir, progress=_print_progress)
    if args.json:
        out = {"model_id": record.id, "controller": record.kind, "path": record.path}
        print(json.dumps(out | {"metrics": record.metrics}))
        return 0
    print(f"model {record.id} ({record.kind}) saved in {record.path}")
    for k, v in record.metrics.items():
        print(f"  {k:24} {v}")
    return 0
