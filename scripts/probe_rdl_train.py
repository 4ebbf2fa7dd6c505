"""Train RDL variants for the straying probes: one model per seed into a models folder.

    python scripts/probe_rdl_train.py --db DB --models DIR --seeds 0 1 2 3 4 \\
        [--autoencoder ID] [--ae-episodes SELECTOR] [--set history_dropout=0.5 ...]

`--set` overrides a field of RDLCfg. Prints one JSON line per model: its folder, the epoch
whose weights were kept and its validation error.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import fields, replace
from pathlib import Path
from typing import Any


def _override(text: str) -> tuple[str, Any]:
    key, _, value = text.partition("=")
    return key, json.loads(value)


def main() -> None:
    import torch

    from rdlnav.data import make_engine
    from rdlnav.learning import TrainCfg, train
    from rdlnav.learning.nets import RDLCfg

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", type=Path, required=True)
    ap.add_argument("--models", type=Path, required=True)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--controller", default="rdl")
    ap.add_argument("--autoencoder", default=None)
    ap.add_argument("--ae-episodes", default=None)
    ap.add_argument("--set", type=_override, action="append", default=[])
    args = ap.parse_args()
    known = {f.name for f in fields(RDLCfg)}
    overrides = dict(args.set)
    if unknown := set(overrides) - known:
        raise SystemExit(f"not fields of RDLCfg: {', '.join(sorted(unknown))}")
    torch.set_num_threads(1)
    engine = make_engine(args.db)
    for seed in args.seeds:
        base = TrainCfg.from_params(
            {
                "controller": args.controller,
                "episodes": "tag=demo",
                "autoencoder_episodes": args.ae_episodes,
                "autoencoder_id": args.autoencoder,
                "seed": seed,
            }
        )
        cfg = replace(base, rdl=replace(base.rdl, **overrides))
        kept: list[tuple[int, float]] = []

        def progress(event: dict[str, Any], kept: list[tuple[int, float]] = kept) -> None:
            if event.get("best"):
                kept.append((event["epoch"], event["val_loss"]))

        rec = train(cfg, engine=engine, models_dir=args.models, progress=progress)
        line = {"model": str(rec.path), "seed": seed, "kept_epoch": kept[-1][0] if kept else None}
        line |= {"val_mse": rec.metrics["val_mse"], "train_mse": rec.metrics["train_mse"]}
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
