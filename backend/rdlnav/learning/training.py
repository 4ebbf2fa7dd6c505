"""Training: the autoencoder, then SDL (least squares), RDL (BPTT) or MLP-LSTM (end to end),
or one of the ablations (MLP without memory, RDL without autoencoder; see kinds.py).

`train(cfg, ...)` reads top to bottom: load and split the episodes, get a frozen encoder (reuse
a compatible one or train it; only SDL and RDL use one), fit the controller, evaluate it on
the validation episodes, register it. Progress goes to a callback as dicts, so the CLI prints
it and a job stores it.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sqlalchemy import Engine

from rdlnav.control import COMMANDS, OutputMode
from rdlnav.learning.dataset import (
    DatasetError,
    EpisodeData,
    load_episodes,
    parse_selector,
    split_episodes,
)
from rdlnav.learning.kinds import ControllerKind, kind_spec
from rdlnav.learning.nets import (
    MLPLSTM,
    Autoencoder,
    AutoencoderCfg,
    ElmanRDL,
    Encoder,
    MLPLSTMCfg,
    RDLCfg,
)
from rdlnav.learning.registry import (
    ModelError,
    ModelRecord,
    current_layout,
    list_models,
    load_record,
    load_tensors,
    save_model,
)

__all__ = ["Cancelled", "TrainCfg", "train", "train_autoencoder"]

Progress = Callable[[dict[str, Any]], None]
N_GRID = 96
SCALE = 30.0  # commands are learned in units of 30 degrees
_COMMAND_VALUES = torch.tensor(COMMANDS.values, dtype=torch.float32)


class Cancelled(Exception):
    """Training was asked to stop."""


@dataclass(frozen=True, kw_only=True)
class TrainCfg:
    """One training run. The paper's values are the defaults of the nested configs."""

    controller: ControllerKind = "rdl"
    episodes: str | None = None
    autoencoder_episodes: str | None = None
    autoencoder_id: str | None = None
    seed: int = 0
    val_fraction: float = 0.2
    # Continuous is the default: on the Test world snapping made the learned controllers zigzag
    # out of view (RDL: 3 lost trajectories and 836 too-far steps in 1800, against 0 and 78).
    output_mode: OutputMode = "continuous"
    autoencoder: AutoencoderCfg = field(default_factory=AutoencoderCfg)
    rdl: RDLCfg = field(default_factory=RDLCfg)
    mlp_lstm: MLPLSTMCfg = field(default_factory=MLPLSTMCfg)


def _noop(_: dict[str, Any]) -> None:
    pass


def _grid_norm(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = frames.mean(axis=0)
    std = frames.std(axis=0) + 1e-4
    return mean.astype(np.float32), std.astype(np.float32)


# -- autoencoder --------------------------------------------------------------------------------


def train_autoencoder(
    grids: np.ndarray,
    cfg: AutoencoderCfg,
    *,
    seed: int,
    models_dir: Path,
    dataset: dict[str, Any],
    progress: Progress = _noop,
    should_stop: Callable[[], bool] = lambda: False,
) -> ModelRecord:
    """Fit the deep autoencoder to depth grids (MSE, eq. 5) and register it."""
    torch.manual_seed(seed)
    mean, std = _grid_norm(grids)
    x = torch.from_numpy((grids - mean) / std)
    rng = np.random.default_rng(seed)
    val_idx = rng.permutation(len(x))[: max(1, len(x) // 10)]
    mask = np.ones(len(x), dtype=bool)
    mask[val_idx] = False
    x_train, x_val = x[mask], x[~mask]
    net = Autoencoder(cfg)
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
                    "val_loss": _ae_loss(net, x_val),
                }
            )
    val = _ae_loss(net, x_val)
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
        metrics={"val_reconstruction_mse": val, "frames": int(len(grids))},
    )


@torch.no_grad()
def _ae_loss(net: Autoencoder, x: torch.Tensor) -> float:
    # Evaluation only: no graph, so memory stays flat however large the set.
    return float(torch.mean((net(x) - x) ** 2))


def _find_autoencoder(cfg: TrainCfg, models_dir: Path) -> ModelRecord | None:
    if cfg.autoencoder_id:
        rec = load_record(cfg.autoencoder_id, models_dir)
        if rec.kind != "autoencoder":
            raise ModelError(f"{cfg.autoencoder_id} is a {rec.kind} model, not an autoencoder")
        rec.check_layout()
        return rec
    layout = current_layout()["hash"]
    widths = list(cfg.autoencoder.widths)
    for rec in list_models(models_dir, kind="autoencoder"):
        if rec.layout.get("hash") == layout and rec.config["autoencoder"]["widths"] == widths:
            return rec
    return None


def _load_encoder(rec: ModelRecord) -> Encoder:
    enc = Encoder(tuple(rec.config["autoencoder"]["widths"]))
    tensors = load_tensors(rec)
    enc.load_state_dict(
        {k[len("encoder.") :]: v for k, v in tensors.items() if k.startswith("encoder.")}
    )
    for p in enc.parameters():
        p.requires_grad_(False)  # frozen: the paper reuses the trained encoder as is
    return enc.eval()


# -- controller inputs --------------------------------------------------------------------------


def _inputs(
    ep: EpisodeData, kind: ControllerKind, enc: Encoder | None, mean: np.ndarray, std: np.ndarray
) -> np.ndarray:
    x = ((ep.features[:, :N_GRID] - mean) / std).astype(np.float32)
    if enc is not None:
        with torch.no_grad():
            x = enc(torch.from_numpy(x)).numpy()
    if not kind_spec(kind).uses_expert_features:
        return x
    return np.concatenate([x, ep.features[:, N_GRID:]], axis=1).astype(np.float32)


def _windows(
    seqs: list[tuple[np.ndarray, np.ndarray]], window: int
) -> list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
    """Cut episodes into aligned windows: (inputs, targets, valid mask), one batch per slot.

    Window k of every episode is in batch k, so the state at the end of batch k is the right
    start state for batch k + 1 (truncated BPTT over whole episodes).
    """
    longest = max(len(y) for _, y in seqs)
    n_in = seqs[0][0].shape[1]
    batches = []
    for start in range(0, longest, window):
        xs = np.zeros((len(seqs), window, n_in), np.float32)
        ys = np.zeros((len(seqs), window), np.float32)
        ms = np.zeros((len(seqs), window), np.float32)
        for i, (x, y) in enumerate(seqs):
            part = slice(start, min(start + window, len(y)))
            n = part.stop - part.start
            if n > 0:
                xs[i, :n], ys[i, :n], ms[i, :n] = x[part], y[part] / SCALE, 1.0
        batches.append((torch.from_numpy(xs), torch.from_numpy(ys), torch.from_numpy(ms)))
    return batches


def _detach(state: Any) -> Any:
    return tuple(s.detach() for s in state) if isinstance(state, tuple) else state.detach()


def _fit_recurrent(
    net: ElmanRDL | MLPLSTM,
    seqs: list[tuple[np.ndarray, np.ndarray]],
    *,
    epochs: int,
    window: int,
    lr: float,
    weight_decay: float,
    clip: float,
    val: list[tuple[np.ndarray, np.ndarray]],
    progress: Progress,
    should_stop: Callable[[], bool],
) -> None:
    batches = _windows(seqs, window)
    opt = torch.optim.Adam(net.parameters(), lr=lr, weight_decay=weight_decay)
    best: tuple[float, dict[str, torch.Tensor]] | None = None
    for epoch in range(epochs):
        if should_stop():
            raise Cancelled
        state = net.initial_state(len(seqs))
        total, count = 0.0, 0.0
        for x, y, m in batches:
            out, state = net(x, state)
            if getattr(net, "classes", False):  # cross-entropy over the commands
                target = _command_index(y * SCALE)
                per_step = torch.nn.functional.cross_entropy(
                    out.reshape(-1, out.shape[-1]), target.reshape(-1), reduction="none"
                ).reshape(m.shape)
            else:
                per_step = (out - y) ** 2
            loss = torch.sum(m * per_step) / torch.clamp(m.sum(), min=1.0)
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), clip)
            opt.step()
            state = _detach(state)
            total += loss.item() * float(m.sum())
            count += float(m.sum())
        if epoch % 10 == 0 or epoch == epochs - 1:
            mean_loss = total / count
            event = {
                "phase": "controller",
                "epoch": epoch + 1,
                "epochs": epochs,
                # Squared degrees for regression; nats (cross-entropy) for a classifier.
                "loss": mean_loss if getattr(net, "classes", False) else mean_loss * SCALE**2,
            }
            if val:
                event["val_loss"] = _evaluate(net, val)["loss"]
                # Early stopping: keep the weights that did best on the validation episodes.
                if best is None or event["val_loss"] < best[0]:
                    best = (event["val_loss"], copy.deepcopy(net.state_dict()))
                    event["best"] = True
            progress(event)
    if best is not None:
        net.load_state_dict(best[1])


@torch.no_grad()
def _predict(net: ElmanRDL | MLPLSTM | torch.nn.Linear, x: np.ndarray) -> np.ndarray:
    # Run over the whole episode in order, carrying the state, as the robot would.
    t = torch.from_numpy(x)[None]
    if isinstance(net, torch.nn.Linear):
        return (net(t[0]).squeeze(-1) * SCALE).numpy()
    out, _ = net(t, net.initial_state(1))
    if getattr(net, "classes", False):
        return _COMMAND_VALUES[out[0].argmax(-1)].numpy()
    return (out[0] * SCALE).numpy()


def _command_index(degrees: torch.Tensor) -> torch.Tensor:
    """The index of the nearest command of {-20, 0, +30} for each value."""
    return torch.argmin(torch.abs(degrees[..., None] - _COMMAND_VALUES), dim=-1)


@torch.no_grad()
def _cross_entropy(net: MLPLSTM, seqs: list[tuple[np.ndarray, np.ndarray]]) -> float:
    total, n = 0.0, 0
    for x, y in seqs:
        logits, _ = net(torch.from_numpy(x)[None], net.initial_state(1))
        target = _command_index(torch.from_numpy(y.astype(np.float32)))
        total += float(torch.nn.functional.cross_entropy(logits[0], target, reduction="sum"))
        n += len(y)
    return total / max(n, 1)


def _evaluate(net: Any, seqs: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    preds = np.concatenate([_predict(net, x) for x, _ in seqs])
    labels = np.concatenate([y for _, y in seqs])
    snapped = np.array([COMMANDS.snap(float(p)) for p in preds])
    mse = float(np.mean((preds - labels) ** 2))
    # What early stopping minimises: the training loss, measured on held-out episodes.
    loss = _cross_entropy(net, seqs) if getattr(net, "classes", False) else mse
    return {"mse": mse, "command_accuracy": float(np.mean(snapped == labels)), "loss": loss}


def _fit_sdl(seqs: list[tuple[np.ndarray, np.ndarray]]) -> torch.nn.Linear:
    """Least squares in one pass: weights and bias of the linear output unit."""
    x = np.concatenate([s[0] for s in seqs])
    y = np.concatenate([s[1] for s in seqs]) / SCALE
    a = np.concatenate([x, np.ones((len(x), 1), np.float32)], axis=1)
    w, *_ = np.linalg.lstsq(a.astype(np.float64), y.astype(np.float64), rcond=None)
    head = torch.nn.Linear(x.shape[1], 1)
    with torch.no_grad():
        head.weight.copy_(torch.from_numpy(w[:-1].astype(np.float32))[None])
        head.bias.fill_(float(w[-1]))
    return head


# -- the whole run ------------------------------------------------------------------------------


def train(
    cfg: TrainCfg,
    *,
    engine: Engine,
    models_dir: Path,
    progress: Progress = _noop,
    should_stop: Callable[[], bool] = lambda: False,
) -> ModelRecord:
    """Train and register one controller; returns its record (metrics included)."""
    t0 = time.perf_counter()
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    selector = parse_selector(cfg.episodes)
    episodes = load_episodes(engine, selector)
    if not episodes:
        raise DatasetError(
            f"no episodes match {selector.as_text()!r}: record or collect some "
            f"first (rdlnav collect), or change --episodes"
        )
    train_eps, val_eps = split_episodes(episodes, val_fraction=cfg.val_fraction, seed=cfg.seed)
    frames = sum(len(e) for e in train_eps)
    progress(
        {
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
    )

    enc, ae = None, None
    if not kind_spec(cfg.controller).uses_encoder:
        mean, std = _grid_norm(np.concatenate([e.features[:, :N_GRID] for e in train_eps]))
    else:
        ae = _find_autoencoder(cfg, models_dir)
        if ae is None:
            ae_sel = parse_selector(cfg.autoencoder_episodes)
            grids = np.concatenate([e.features[:, :N_GRID] for e in load_episodes(engine, ae_sel)])
            progress(
                {
                    "phase": "autoencoder",
                    "log": f"training the autoencoder on {len(grids)} depth grids",
                }
            )
            ae = train_autoencoder(
                grids,
                cfg.autoencoder,
                seed=cfg.seed,
                models_dir=models_dir,
                dataset={"episodes": ae_sel.as_text(), "frames": len(grids)},
                progress=progress,
                should_stop=should_stop,
            )
        else:
            progress({"phase": "autoencoder", "log": f"reusing autoencoder {ae.id}"})
        enc = _load_encoder(ae)
        mean = np.array(ae.normalisation["grid_mean"], np.float32)
        std = np.array(ae.normalisation["grid_std"], np.float32)

    def seqs(eps: list[EpisodeData]) -> list[tuple[np.ndarray, np.ndarray]]:
        return [(_inputs(e, cfg.controller, enc, mean, std), e.commands) for e in eps]

    train_seqs, val_seqs = seqs(train_eps), seqs(val_eps)
    in_norm: dict[str, list[float]] = {}
    if kind_spec(cfg.controller).net == "elman" and cfg.rdl.standardize_inputs:
        x = np.concatenate([x for x, _ in train_seqs])
        in_mean, in_std = x.mean(axis=0), np.maximum(x.std(axis=0), 1e-3)
        in_norm = {"input_mean": in_mean.tolist(), "input_std": in_std.tolist()}

        def standardize(
            ss: list[tuple[np.ndarray, np.ndarray]],
        ) -> list[tuple[np.ndarray, np.ndarray]]:
            return [(((x - in_mean) / in_std).astype(np.float32), y) for x, y in ss]

        train_seqs, val_seqs = standardize(train_seqs), standardize(val_seqs)
    net: Any
    if kind_spec(cfg.controller).net == "linear":
        net = _fit_sdl(train_seqs)
        config: dict[str, Any] = {}
    elif kind_spec(cfg.controller).net == "elman":
        net = ElmanRDL(train_seqs[0][0].shape[1], cfg.rdl.hidden)
        r = cfg.rdl
        _fit_recurrent(
            net,
            train_seqs,
            epochs=r.epochs,
            window=r.window,
            lr=r.lr,
            weight_decay=r.weight_decay,
            clip=r.clip_grad,
            val=val_seqs,
            progress=progress,
            should_stop=should_stop,
        )
        config = {"rdl": asdict(r)}
    else:
        m = replace(cfg.mlp_lstm, memory=kind_spec(cfg.controller).memory)
        net = MLPLSTM(N_GRID, m)
        _fit_recurrent(
            net,
            train_seqs,
            epochs=m.epochs,
            window=m.window,
            lr=m.lr,
            weight_decay=m.weight_decay,
            clip=m.clip_grad,
            val=val_seqs,
            progress=progress,
            should_stop=should_stop,
        )
        config = {"mlp_lstm": asdict(m)}

    train_m = _evaluate(net, train_seqs)
    val_m = _evaluate(net, val_seqs) if val_seqs else {}
    metrics = {
        "train_mse": train_m["mse"],
        "train_command_accuracy": train_m["command_accuracy"],
        "val_mse": val_m.get("mse"),
        "val_command_accuracy": val_m.get("command_accuracy"),
        "train_frames": frames,
        "val_frames": sum(len(e) for e in val_eps),
        "train_episodes": len(train_eps),
        "val_episodes": len(val_eps),
        "relabelled_frames": sum(e.relabelled for e in episodes),
        "excluded_frames": sum(e.excluded for e in episodes),
        "train_seconds": round(time.perf_counter() - t0, 2),
    }
    tensors = {f"head.{k}": v for k, v in net.state_dict().items()}
    if enc is not None:
        tensors |= {f"encoder.{k}": v for k, v in enc.state_dict().items()}
    config |= {
        "controller": cfg.controller,
        "output_mode": cfg.output_mode,
        "seed": cfg.seed,
        "scale_deg": SCALE,
        "n_inputs": int(train_seqs[0][0].shape[1]),
    }
    if ae is not None:
        config["autoencoder"] = ae.config["autoencoder"]
    record = save_model(
        models_dir,
        kind=cfg.controller,
        tensors=tensors,
        config=config,
        layout=current_layout(),
        normalisation={"grid_mean": mean.tolist(), "grid_std": std.tolist()} | in_norm,
        dataset={
            "episodes": selector.as_text(),
            "train_episode_ids": [e.episode_id for e in train_eps],
            "val_episode_ids": [e.episode_id for e in val_eps],
        },
        metrics=metrics,
        autoencoder_id=ae.id if ae else None,
    )
    progress({"phase": "done", "model_id": record.id, "metrics": metrics})
    return record
