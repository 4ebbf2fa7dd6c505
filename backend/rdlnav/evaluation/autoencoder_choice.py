"""The reproduction's autoencoder, chosen on validation drives of the Train world.

With the data, the recipe and the controller seeds fixed, the autoencoder's own seed moves the
method's falls on the Train world from under one to nearly eight a run
(docs/notes/rdl-probes.md), and its reconstruction error does not tell the good ones from the
bad. So, when several seeds are given, the reproduction trains one autoencoder per seed, trains
the method's controller with every controller seed on each, drives each of those models from
the Train world's validation start poses, and keeps the autoencoder whose models score best
there: the mean of `val_score` over its models (the measure DAgger rounds are chosen by),
the lowest seed of equals. The Test world plays no part. Every other controller that uses an
autoencoder then shares the chosen one, and the chosen autoencoder's models of the method are
the method's models of Table I.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rdlnav.evaluation.executors import run_many
from rdlnav.evaluation.run import RunSpec
from rdlnav.evaluation.stages import train_autoencoders, train_jobs
from rdlnav.learning.dagger import val_score
from rdlnav.learning.dagger_drive import VAL_KEYS

__all__ = ["AutoencoderChoice", "choose_autoencoder"]

Log = Callable[[str], None]


@dataclass(frozen=True, kw_only=True)
class AutoencoderChoice:
    """The chosen autoencoder, the method's models trained on it, and every candidate's row
    (its seed, id, reconstruction errors and its models' validation) for the report."""

    autoencoder_id: str
    models: list[dict[str, Any]]
    candidates: list[dict[str, Any]]

    def as_dict(self, *, controller: str, starts: Sequence[int], steps: int) -> dict[str, Any]:
        """results.json's "autoencoder_choice"."""
        return {
            "controller": controller,
            "val_starts": list(starts),
            "val_steps": steps,
            "chosen": self.autoencoder_id,
            "candidates": self.candidates,
        }


def choose_autoencoder(
    seeds: Sequence[int],
    *,
    controller: str,
    controller_seeds: Sequence[int],
    train_world: Path,
    val_starts: Sequence[int],
    val_steps: int,
    db: Path,
    models_dir: Path,
    epochs: int | None,
    autoencoder_epochs: int | None,
    workers: int | None,
    log: Log,
) -> AutoencoderChoice:
    """Train an autoencoder per seed and `controller` with every controller seed on each;
    keep the autoencoder whose models validate best on `train_world` (module docstring)."""
    if not seeds:
        raise ValueError("choose_autoencoder needs at least one autoencoder seed")
    aes = train_autoencoders(
        seeds, db=db, models_dir=models_dir, epochs=autoencoder_epochs, workers=workers
    )
    log(f"trained {len(aes)} autoencoders (seeds {', '.join(map(str, seeds))})")
    params = [
        {"controller": controller, "seed": s, "autoencoder_id": ae["autoencoder_id"]}
        for ae in aes
        for s in controller_seeds
    ]
    models = train_jobs(params, db=db, models_dir=models_dir, epochs=epochs, workers=workers)
    log(f"trained {len(models)} {controller} models, {len(controller_seeds)} per autoencoder")
    if len(aes) == 1:  # nothing to choose between: no validation drives
        only = aes[0] | {"models": [m["model_id"] for m in models]}
        return AutoencoderChoice(
            autoencoder_id=aes[0]["autoencoder_id"], models=models, candidates=[only]
        )
    vals = _validate(models, train_world, val_starts, val_steps, workers, log)
    candidates = []
    for ae in aes:
        mine = [
            (m, v)
            for m, v in zip(models, vals, strict=True)
            if m["autoencoder_id"] == ae["autoencoder_id"]
        ]
        scores = [val_score(v) for _, v in mine]
        candidates.append(
            ae
            | {
                "models": [m["model_id"] for m, _ in mine],
                "val_scores": [round(s, 4) for s in scores],
                "val_score": round(sum(scores) / len(scores), 4),
            }
            | {k: sum(v[k] for _, v in mine) for k in VAL_KEYS}
        )
    best = min(candidates, key=lambda c: (c["val_score"], c["seed"]))
    log(
        "autoencoder scores on validation: "
        + ", ".join(f"seed {c['seed']} {c['val_score']:.2f}" for c in candidates)
        + f"; kept seed {best['seed']}"
    )
    chosen = [m for m in models if m["autoencoder_id"] == best["autoencoder_id"]]
    return AutoencoderChoice(
        autoencoder_id=best["autoencoder_id"], models=chosen, candidates=candidates
    )


def _validate(
    models: list[dict[str, Any]],
    world: Path,
    starts: Sequence[int],
    steps: int,
    workers: int | None,
    log: Log,
) -> list[dict[str, Any]]:
    """Each model alone from each start pose of `world`: its runs' failures summed, in the
    form `val_score` reads."""
    specs = [
        RunSpec(model=m["path"], world=str(world), index=i, start=s, seed=m["seed"], steps=steps)
        for m in models
        for i, s in enumerate(starts)
    ]
    log(f"autoencoder validation: {len(specs)} runs of {steps} steps on {world.stem}")
    results = iter(run_many(specs, workers=workers))
    out = []
    for _ in models:
        runs = [next(results)["failures"] for _ in starts]
        out.append({"runs": runs, "steps": steps} | {k: sum(r[k] for r in runs) for k in VAL_KEYS})
    return out
