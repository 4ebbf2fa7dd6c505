"""The deep autoencoder's training (MSE, eq. 5), and the choice of the one a run reuses."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sqlalchemy import Engine

from rdlnav.learning.config import TrainCfg
from rdlnav.learning.dataset import load_episodes, parse_selector
from rdlnav.learning.inputs import N_GRID, grid_normalisation
from rdlnav.learning.nets import Autoencoder, AutoencoderCfg
from rdlnav.learning.progress import Cancelled, Progress, StopCheck, never, quiet
from rdlnav.learning.registry import (
    ModelError,
    ModelRecord,
    current_layout,
    list_models,
    load_record,
    save_model,
)

__all__ = ["autoencoder_for", "fit_autoencoder", "train_autoencoder"]


def train_autoencoder(
    grids: np.ndarray,
    cfg: AutoencoderCfg,
    *,
    seed: int,
    models_dir: Path,
    dataset: dict[str, Any],
    progress: Progress = quiet,
    should_stop: StopCheck = never,
) -> ModelRecord:
    """Fit the deep autoencoder to depth grids (MSE, eq. 5) and register it."""
    torch.manual_seed(seed)
    mean, std = grid_normalisation(grids)
    x_train, x_val = _split(torch.from_numpy((grids - mean) / std), seed)
    net = Autoencoder(cfg)
    _fit(net, x_train, x_val, cfg, progress=progress, should_stop=should_stop)
    tensors = {f"encoder.{k}": v for k, v in net.encoder.state_dict().items()}
    tensors |= {f"decoder.{k}": v for k, v in net.decoder.state_dict().items()}
    return save_model(
        models_dir,
        kind="autoencoder",
        tensors=tensors,
        config={"autoencoder": asdict(cfg)},
        layout=current_layout(),
        normalisation={"grid_mean": mean.tolist(), "grid_std": std.tolist()},
        dataset=dataset,
        metrics={"val_reconstruction_mse": _loss(net, x_val), "frames": int(len(grids))},
    )


def _split(x: torch.Tensor, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """A tenth of the grids (at least one), drawn at random, held out for validation."""
    rng = np.random.default_rng(seed)
    val_idx = rng.permutation(len(x))[: max(1, len(x) // 10)]
    mask = np.ones(len(x), dtype=bool)
    mask[val_idx] = False
    return x[mask], x[~mask]


def _fit(
    net: Autoencoder,
    x_train: torch.Tensor,
    x_val: torch.Tensor,
    cfg: AutoencoderCfg,
    *,
    progress: Progress,
    should_stop: StopCheck,
) -> None:
    """Adam on the reconstruction error, in shuffled minibatches."""
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    for epoch in range(cfg.epochs):
        if should_stop():
            raise Cancelled
        perm = torch.randperm(len(x_train))
        total = 0.0
        for i in range(0, len(perm), cfg.batch_size):
            batch = x_train[perm[i : i + cfg.batch_size]]
            loss = torch.mean((net(batch) - batch) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(batch)
        if epoch % 5 == 0 or epoch == cfg.epochs - 1:
            progress(
                {
                    "phase": "autoencoder",
                    "epoch": epoch + 1,
                    "epochs": cfg.epochs,
                    "loss": total / len(x_train),
                    "val_loss": _loss(net, x_val),
                }
            )


@torch.no_grad()
def _loss(net: Autoencoder, x: torch.Tensor) -> float:
    # Evaluation only: no graph, so memory stays flat however large the set.
    return float(torch.mean((net(x) - x) ** 2))


def _reusable(cfg: TrainCfg, models_dir: Path) -> ModelRecord | None:
    """The autoencoder named by the run, or the newest one of the same layout and widths."""
    if cfg.autoencoder_id:
        rec = load_record(cfg.autoencoder_id, models_dir)
        if rec.kind != "autoencoder":
            raise ModelError(f"{cfg.autoencoder_id} is a {rec.kind} model, not an autoencoder")
        rec.check_layout()
        return rec
    layout = current_layout()["hash"]
    widths = list(cfg.autoencoder.widths)
    for rec in list_models(models_dir, kind="autoencoder"):
        saved = rec.config.get("autoencoder")
        if rec.layout.get("hash") == layout and isinstance(saved, dict):
            if saved.get("widths") == widths:
                return rec
    return None


def autoencoder_for(
    cfg: TrainCfg,
    *,
    engine: Engine,
    models_dir: Path,
    progress: Progress,
    should_stop: StopCheck,
) -> ModelRecord:
    """The autoencoder a run uses: the one it names, a compatible one, or one trained now."""
    ae = _reusable(cfg, models_dir)
    if ae is not None:
        progress({"phase": "autoencoder", "log": f"reusing autoencoder {ae.id}"})
        return ae
    return fit_autoencoder(
        cfg, engine=engine, models_dir=models_dir, progress=progress, should_stop=should_stop
    )


def fit_autoencoder(
    cfg: TrainCfg,
    *,
    engine: Engine,
    models_dir: Path,
    progress: Progress = quiet,
    should_stop: StopCheck = never,
) -> ModelRecord:
    """A new autoencoder of the run's recipe and seed on its `autoencoder_episodes`' depth
    grids, registered."""
    selector = parse_selector(cfg.autoencoder_episodes)
    grids = np.concatenate([e.features[:, :N_GRID] for e in load_episodes(engine, selector)])
    log = f"training the autoencoder on {len(grids)} depth grids"
    progress({"phase": "autoencoder", "log": log})
    return train_autoencoder(
        grids,
        cfg.autoencoder,
        seed=cfg.seed,
        models_dir=models_dir,
        dataset={"episodes": selector.as_text(), "frames": len(grids)},
        progress=progress,
        should_stop=should_stop,
    )
