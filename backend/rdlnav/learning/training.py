"""Training a controller: SDL (least squares), RDL (BPTT), the MLP-LSTM (end to end), or one of
the ablations (see kinds.py).

`train(cfg, ...)` reads top to bottom: load and split the episodes (those marked as validation
in the labeler, else a random 20%), check the data, get a frozen encoder (reuse a compatible one
or train it; only the kinds with `uses_encoder` take one), fit the kind's head, evaluate it on
the validation episodes, check the result, register it. Progress goes to a callback as dicts,
so the CLI prints it and a job stores it; warnings (guardrails.py) go with it and into the
model's metrics.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sqlalchemy import Engine
from sqlmodel import Session, col, select

from rdlnav.data import Episode
from rdlnav.learning.autoencoder_training import autoencoder_for
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.dataset import (
    DatasetError,
    EpisodeData,
    EpisodeSelector,
    load_episodes,
    parse_selector,
    split_episodes,
)
from rdlnav.learning.guardrails import (
    Finding,
    NoEpisodes,
    check_data,
    check_result,
    summarise,
)
from rdlnav.learning.heads import Head, RecurrentHead, build_head
from rdlnav.learning.inputs import (
    N_GRID,
    InputPath,
    frozen_encoder,
    grid_normalisation,
    history_dropout,
)
from rdlnav.learning.kinds import KindSpec, kind_spec
from rdlnav.learning.nets import SCALE, Encoder
from rdlnav.learning.progress import Progress, StopCheck, never, quiet
from rdlnav.learning.registry import (
    ModelRecord,
    current_layout,
    load_weights,
    require,
    require_vector,
    require_widths,
    save_model,
)

__all__ = ["check_training_data", "train"]


def train(
    cfg: TrainCfg,
    *,
    engine: Engine,
    models_dir: Path,
    progress: Progress = quiet,
    should_stop: StopCheck = never,
) -> ModelRecord:
    """Train and register one controller; returns its record (metrics included)."""
    t0 = time.perf_counter()
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    spec = kind_spec(cfg.controller)
    selector = parse_selector(cfg.episodes)
    episodes = _episodes(engine, selector)
    train_eps, val_eps = _split(cfg, engine, episodes)
    _, data_findings = check_data(train_eps, val_eps, memory=spec.memory)
    progress(_data_event(episodes, train_eps, val_eps))
    for f in data_findings:
        progress({"phase": "data", "warning": f.as_dict(), "log": f"warning: {f.message}"})

    ae: ModelRecord | None = None
    if spec.uses_encoder:
        ae = autoencoder_for(
            cfg, engine=engine, models_dir=models_dir, progress=progress, should_stop=should_stop
        )
    path = _input_path(spec, ae, train_eps)
    # The head's initial weights are the next draws from the generator seeded above.
    head = build_head(spec, path.n_inputs, cfg)
    if head.standardize_inputs:
        path = path.standardised_on([e.features for e in train_eps])
    if isinstance(head, RecurrentHead) and spec.net == "elman":
        head.dropout = history_dropout(path, cfg.rdl.history_dropout)
    train_seqs, val_seqs = _seqs(path, train_eps), _seqs(path, val_eps)
    progress(_head_event(spec, head, train_eps))
    val_losses: list[tuple[int, float]] = []
    head.fit(
        train_seqs,
        val_seqs,
        progress=_kept_val_losses(progress, val_losses),
        should_stop=should_stop,
    )

    metrics = _metrics(head, train_seqs, val_seqs, episodes, train_eps, val_eps)
    metrics["train_seconds"] = round(time.perf_counter() - t0, 2)
    findings = data_findings + check_result(metrics, val_losses)
    metrics["warnings"] = [f.as_dict() for f in findings]
    for f in findings[len(data_findings) :]:
        progress({"phase": "done", "warning": f.as_dict(), "log": f"warning: {f.message}"})
    record = save_model(
        models_dir,
        kind=cfg.controller,
        tensors=_tensors(head, path),
        config=_config(cfg, head, path, ae),
        layout=current_layout(),
        normalisation=path.normalisation(),
        dataset=_dataset(selector, train_eps, val_eps),
        metrics=metrics,
        autoencoder_id=ae.id if ae else None,
    )
    progress({"phase": "done", "model_id": record.id, "metrics": metrics})
    return record


def check_training_data(cfg: TrainCfg, *, engine: Engine) -> dict[str, Any]:
    """What a run of `cfg` would train on, split as it would be, and its data's warnings."""
    spec = kind_spec(cfg.controller)
    try:
        train_eps, val_eps = _split(cfg, engine, _episodes(engine, parse_selector(cfg.episodes)))
    except NoEpisodes as e:
        summary, findings = summarise([], []), [e.finding()]
    except DatasetError as e:  # the selection cannot be trained on as it is; the job would fail
        advice = "change the episodes field, or the episodes' splits in the labeler"
        found = Finding(code="unusable", message=str(e), advice=advice)
        summary, findings = summarise([], []), [found]
    else:
        summary, findings = check_data(train_eps, val_eps, memory=spec.memory)
    return summary.as_dict() | {"warnings": [f.as_dict() for f in findings]}


def _episodes(engine: Engine, selector: EpisodeSelector) -> list[EpisodeData]:
    episodes = load_episodes(engine, selector)
    if not episodes:
        raise NoEpisodes(selector.as_text())
    return episodes


def _split(
    cfg: TrainCfg, engine: Engine, episodes: list[EpisodeData]
) -> tuple[list[EpisodeData], list[EpisodeData]]:
    """The episodes marked as validation in the labeler, if any are; else a random 20%."""
    with Session(engine) as s:
        marked = set(s.exec(select(Episode.id).where(col(Episode.split) == "val")).all())
    val = [e for e in episodes if e.episode_id in marked]
    train = [e for e in episodes if e.episode_id not in marked]
    if val and not train:
        raise DatasetError(
            f"all {len(val)} selected episodes are marked as validation: leave some for "
            "training (split train or none in the labeler)"
        )
    if val:
        return train, val
    return split_episodes(episodes, val_fraction=cfg.val_fraction, seed=cfg.seed)


def _head_event(spec: KindSpec, head: Head, train_eps: list[EpisodeData]) -> dict[str, Any]:
    """The event that starts the controller phase: what is fitted, and its loss's unit."""
    classes = isinstance(head, RecurrentHead) and head.classes
    return {
        "phase": "controller",
        "loss_unit": "nats" if classes else "deg²",
        "log": f"fitting the {spec.label} on {sum(len(e) for e in train_eps)} frames",
    }


def _kept_val_losses(progress: Progress, into: list[tuple[int, float]]) -> Progress:
    """`progress`, keeping each controller epoch's validation loss in `into` on the way."""

    def report(event: dict[str, Any]) -> None:
        if event.get("phase") == "controller" and event.get("val_loss") is not None:
            into.append((int(event["epoch"]), float(event["val_loss"])))
        progress(event)

    return report


def _data_event(
    episodes: list[EpisodeData], train_eps: list[EpisodeData], val_eps: list[EpisodeData]
) -> dict[str, Any]:
    frames = sum(len(e) for e in train_eps)
    return {
        "phase": "data",
        "train_episodes": len(train_eps),
        "val_episodes": len(val_eps),
        "train_frames": frames,
        "val_frames": sum(len(e) for e in val_eps),
        "log": f"{len(train_eps)} training and {len(val_eps)} validation episodes, "
        f"{frames} training frames; labeler: "
        f"{sum(e.relabelled for e in episodes)} frames relabelled, "
        f"{sum(e.excluded for e in episodes)} excluded",
    }


def _input_path(
    spec: KindSpec, ae: ModelRecord | None, train_eps: list[EpisodeData]
) -> InputPath:
    """The grid normalised as the autoencoder was trained on it, else on the training frames."""
    if ae is None:
        mean, std = grid_normalisation(np.concatenate([e.features[:, :N_GRID] for e in train_eps]))
        return InputPath(grid_mean=mean, grid_std=std, expert_features=spec.uses_expert_features)
    widths = require_widths(ae, require(ae, "config.autoencoder.widths", (list, tuple)), N_GRID)
    for k in ("grid_mean", "grid_std"):
        require_vector(ae, f"normalisation.{k}", N_GRID)
    tensors = load_weights(ae, {"encoder.": lambda: Encoder(widths)})  # draws no random numbers
    encoder = frozen_encoder(widths, tensors)
    return InputPath.from_normalisation(
        ae.normalisation, encoder=encoder, expert_features=spec.uses_expert_features
    )


def _seqs(path: InputPath, eps: list[EpisodeData]) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(path(e.features), e.commands) for e in eps]


def _metrics(
    head: Head,
    train_seqs: list[tuple[np.ndarray, np.ndarray]],
    val_seqs: list[tuple[np.ndarray, np.ndarray]],
    episodes: list[EpisodeData],
    train_eps: list[EpisodeData],
    val_eps: list[EpisodeData],
) -> dict[str, Any]:
    train_m = head.evaluate(train_seqs)
    val_m = head.evaluate(val_seqs) if val_seqs else {}
    return {
        "train_mse": train_m["mse"],
        "train_command_accuracy": train_m["command_accuracy"],
        "val_mse": val_m.get("mse"),
        "val_command_accuracy": val_m.get("command_accuracy"),
        "train_frames": sum(len(e) for e in train_eps),
        "val_frames": sum(len(e) for e in val_eps),
        "train_episodes": len(train_eps),
        "val_episodes": len(val_eps),
        "relabelled_frames": sum(e.relabelled for e in episodes),
        "excluded_frames": sum(e.excluded for e in episodes),
    }


def _dataset(
    selector: EpisodeSelector, train_eps: list[EpisodeData], val_eps: list[EpisodeData]
) -> dict[str, Any]:
    return {
        "episodes": selector.as_text(),
        "train_episode_ids": [e.episode_id for e in train_eps],
        "val_episode_ids": [e.episode_id for e in val_eps],
    }


def _tensors(head: Head, path: InputPath) -> dict[str, torch.Tensor]:
    tensors = {f"head.{k}": v for k, v in head.net.state_dict().items()}
    if path.encoder is not None:
        tensors |= {f"encoder.{k}": v for k, v in path.encoder.state_dict().items()}
    return tensors


def _config(
    cfg: TrainCfg, head: Head, path: InputPath, ae: ModelRecord | None
) -> dict[str, Any]:
    config = head.config | {
        "controller": cfg.controller,
        "output_mode": cfg.output_mode,
        "seed": cfg.seed,
        "scale_deg": SCALE,
        "n_inputs": path.n_inputs,
    }
    if ae is not None:
        config["autoencoder"] = ae.config["autoencoder"]
    return config
