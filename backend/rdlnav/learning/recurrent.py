"""Truncated BPTT over whole episodes: how the Elman layer and the MLP-LSTM are fitted."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch

from rdlnav.control import COMMANDS
from rdlnav.learning.nets import SCALE
from rdlnav.learning.progress import Cancelled, Progress, StopCheck

__all__ = [
    "COMMAND_VALUES",
    "InputDropout",
    "RecurrentNet",
    "Schedule",
    "command_index",
    "cross_entropy",
    "fit",
]

Seqs = list[tuple[np.ndarray, np.ndarray]]  # per episode: inputs (T, n) and commands (T,), degrees
COMMAND_VALUES = torch.tensor(COMMANDS.values, dtype=torch.float32)


class RecurrentNet(Protocol):
    """ElmanRDL or MLPLSTM: a sequence in, outputs and the last state out."""

    @property
    def classes(self) -> bool: ...

    def initial_state(self, batch: int) -> Any: ...

    def __call__(self, x: torch.Tensor, state: Any) -> tuple[torch.Tensor, Any]: ...

    def parameters(self) -> Any: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> Any: ...


class Schedule(Protocol):
    """The fields of RDLCfg and MLPLSTMCfg that the fit loop reads."""

    epochs: int
    window: int
    lr: float
    weight_decay: float
    clip_grad: float


@dataclass(frozen=True, kw_only=True)
class InputDropout:
    """Training only: in each window of each episode, with probability `p`, some inputs are
    replaced by fixed values (those of a frame that carries no information in them)."""

    columns: tuple[int, ...]
    fill: tuple[float, ...]
    p: float

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        """x: (batch, time, n) -> a copy, the columns filled in the windows drawn."""
        drop = torch.rand(x.shape[0]) < self.p
        if not bool(drop.any()):
            return x
        x = x.clone()
        for col, value in zip(self.columns, self.fill, strict=True):
            x[drop, :, col] = value
        return x


def command_index(degrees: torch.Tensor) -> torch.Tensor:
    """The index of the nearest command of {-20, 0, +30} for each value."""
    return torch.argmin(torch.abs(degrees[..., None] - COMMAND_VALUES), dim=-1)


def _windows(seqs: Seqs, window: int) -> list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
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


def _epoch(
    net: RecurrentNet,
    opt: torch.optim.Optimizer,
    batches: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]],
    clip: float,
    dropout: InputDropout | None = None,
) -> float:
    """One pass over the windows, the state carried from each to the next; the mean loss."""
    state = net.initial_state(len(batches[0][0]))
    total, count = 0.0, 0.0
    for x, y, m in batches:
        out, state = net(x if dropout is None else dropout(x), state)
        if net.classes:  # cross-entropy over the commands
            target = command_index(y * SCALE)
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
    return total / count


def fit(
    net: RecurrentNet,
    seqs: Seqs,
    *,
    schedule: Schedule,
    validate: Callable[[], float] | None,
    progress: Progress,
    should_stop: StopCheck,
    dropout: InputDropout | None = None,
) -> None:
    """Adam on the masked loss, window by window; `validate` (the loss on held-out episodes)
    picks the epoch whose weights are kept; `dropout` blanks inputs in training windows."""
    batches = _windows(seqs, schedule.window)
    opt = torch.optim.Adam(net.parameters(), lr=schedule.lr, weight_decay=schedule.weight_decay)
    best: tuple[float, dict[str, torch.Tensor]] | None = None
    for epoch in range(schedule.epochs):
        if should_stop():
            raise Cancelled
        mean_loss = _epoch(net, opt, batches, schedule.clip_grad, dropout)
        if epoch % 10 == 0 or epoch == schedule.epochs - 1:
            event: dict[str, Any] = {
                "phase": "controller",
                "epoch": epoch + 1,
                "epochs": schedule.epochs,
                # Squared degrees for regression; nats (cross-entropy) for a classifier.
                "loss": mean_loss if net.classes else mean_loss * SCALE**2,
            }
            if validate is not None:
                event["val_loss"] = validate()
                # Early stopping: keep the weights that did best on the validation episodes.
                if best is None or event["val_loss"] < best[0]:
                    best = (event["val_loss"], copy.deepcopy(net.state_dict()))
                    event["best"] = True
            progress(event)
    if best is not None:
        net.load_state_dict(best[1])


@torch.no_grad()
def cross_entropy(net: RecurrentNet, seqs: Seqs) -> float:
    """Nats per frame of a classifying net over whole episodes, each run from a zero state."""
    total, n = 0.0, 0
    for x, y in seqs:
        logits, _ = net(torch.from_numpy(x)[None], net.initial_state(1))
        target = command_index(torch.from_numpy(y.astype(np.float32)))
        total += float(torch.nn.functional.cross_entropy(logits[0], target, reduction="sum"))
        n += len(y)
    return total / max(n, 1)
