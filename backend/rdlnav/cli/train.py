"""`rdlnav train`: a controller trained on recorded episodes, saved in the model registry."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rdlnav.cli.args import add_db, add_json, add_mode, database, positive_int
from rdlnav.cli.progress import Progress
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


def _epoch_line(event: dict[str, Any]) -> str:
    val = f", val {event['val_loss']:.4g}" if event.get("val_loss") is not None else ""
    return f"loss {event['loss']:.4g}{val}"


class _TrainProgress:
    """Training events on stderr: a bar per phase on a terminal, else one line an epoch."""

    def __init__(self) -> None:
        self.phase: str | None = None
        self.bar: Progress | None = None

    def __call__(self, event: dict[str, Any]) -> None:
        if "log" in event:
            self._line(f"train: {event['log']}")
        elif "epoch" in event and not sys.stderr.isatty():
            print(
                f"train: {event['phase']} epoch {event['epoch']}/{event['epochs']}: "
                + _epoch_line(event),
                file=sys.stderr,
                flush=True,
            )
        elif "epoch" in event:
            if event["phase"] != self.phase or self.bar is None:
                self.close()
                self.phase = event["phase"]
                self.bar = Progress(f"train {self.phase}", event["epochs"], unit="epochs")
            self.bar.update(event["epoch"], note=_epoch_line(event))

    def _line(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text)
        else:
            print(text, file=sys.stderr, flush=True)

    def close(self) -> None:
        """End the current phase's bar."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None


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
    progress = _TrainProgress()
    try:
        record = train(cfg, engine=engine, models_dir=models_dir, progress=progress)
    finally:
        progress.close()
    if args.json:
        out = {"model_id": record.id, "controller": record.kind, "path": record.path}
        print(json.dumps(out | {"metrics": record.metrics}))
        return 0
    print(f"model {record.id} ({record.kind}) saved in {record.path}")
    for k, v in record.metrics.items():
        print(f"  {k:24} {v}")
    return 0
