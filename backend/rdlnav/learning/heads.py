"""The network a controller kind ends in: how it is built, fitted, and read as degrees.

`build_head` is the one place where a kind's `net` becomes a network; training fits what it
returns, and the learned controller loads saved weights into it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import asdict, replace
from typing import Any

import numpy as np
import torch
from torch import nn

from rdlnav.control import COMMANDS
from rdlnav.learning import recurrent
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.kinds import KindSpec
from rdlnav.learning.nets import MLPLSTM, SCALE, ElmanRDL
from rdlnav.learning.progress import Progress, StopCheck

__all__ = ["Head", "LinearHead", "RecurrentHead", "build_head"]

Seqs = list[tuple[np.ndarray, np.ndarray]]  # per episode: inputs (T, n) and commands (T,), degrees
State = Any  # what a recurrent net carries from one step to the next; None for SDL


class Head(ABC):
    """A kind's network and what training and driving ask of it."""

    net: nn.Module  # its weights are saved as "head.*"
    config: dict[str, Any]  # the section of the model's config that rebuilds it
    standardize_inputs: bool = False  # fit on inputs standardised with training-set statistics

    @abstractmethod
    def fit(self, train: Seqs, val: Seqs, *, progress: Progress, should_stop: StopCheck) -> None:
        """Fit the weights to the training episodes (`val` may pick among epochs)."""

    @abstractmethod
    def predict(self, x: np.ndarray) -> np.ndarray:
        """The commands in degrees over one episode's inputs (T, n), in order."""

    @abstractmethod
    def initial_state(self) -> State:
        """The state before the first frame of an episode."""

    @abstractmethod
    def drive(self, x: torch.Tensor, state: State) -> tuple[float, State]:
        """One frame's inputs (1, n) -> the command in degrees and the next state."""

    def evaluate(self, seqs: Seqs) -> dict[str, float]:
        """MSE in squared degrees, the share of frames whose snapped command is the label, and
        the training loss measured on `seqs` (what early stopping minimises)."""
        preds = np.concatenate([self.predict(x) for x, _ in seqs])
        labels = np.concatenate([y for _, y in seqs])
        snapped = np.array([COMMANDS.snap(float(p)) for p in preds])
        mse = float(np.mean((preds - labels) ** 2))
        accuracy = float(np.mean(snapped == labels))
        return {"mse": mse, "command_accuracy": accuracy, "loss": self._loss(seqs, mse)}

    def _loss(self, seqs: Seqs, mse: float) -> float:
        return mse  # a regression is trained on its squared error


class LinearHead(Head):
    """Basic SDL: one linear output unit, its weights from least squares in one pass."""

    def __init__(self, n_inputs: int) -> None:
        self.net = nn.Linear(n_inputs, 1)
        self.config = {}

    def fit(self, train: Seqs, val: Seqs, *, progress: Progress, should_stop: StopCheck) -> None:
        x = np.concatenate([s[0] for s in train])
        y = np.concatenate([s[1] for s in train]) / SCALE
        a = np.concatenate([x, np.ones((len(x), 1), np.float32)], axis=1)
        w, *_ = np.linalg.lstsq(a.astype(np.float64), y.astype(np.float64), rcond=None)
        with torch.no_grad():
            self.net.weight.copy_(torch.from_numpy(w[:-1].astype(np.float32))[None])
            self.net.bias.fill_(float(w[-1]))

    @torch.no_grad()
    def predict(self, x: np.ndarray) -> np.ndarray:
        return (self.net(torch.from_numpy(x)).squeeze(-1) * SCALE).numpy()

    def initial_state(self) -> State:
        return None

    def drive(self, x: torch.Tensor, state: State) -> tuple[float, State]:
        return float(self.net(x).reshape(-1)[0]) * SCALE, None


class RecurrentHead(Head):
    """RDL's Elman layer, or the MLP-LSTM (with or without its LSTM): fitted by truncated BPTT,
    run over an episode in order with the state carried from frame to frame."""

    def __init__(
        self,
        net: ElmanRDL | MLPLSTM,
        schedule: recurrent.Schedule,
        config: dict[str, Any],
        *,
        standardize_inputs: bool,
    ) -> None:
        self.net = net
        self.schedule = schedule
        self.config = config
        self.standardize_inputs = standardize_inputs
        self.dropout: recurrent.InputDropout | None = None  # set by training, training only

    @property
    def classes(self) -> bool:
        """True when the output is one logit per command rather than a value in degrees."""
        return self.net.classes

    def _loss(self, seqs: Seqs, mse: float) -> float:
        return recurrent.cross_entropy(self.net, seqs) if self.classes else mse

    def fit(self, train: Seqs, val: Seqs, *, progress: Progress, should_stop: StopCheck) -> None:
        recurrent.fit(
            self.net,
            train,
            schedule=self.schedule,
            validate=(lambda: self.evaluate(val)["loss"]) if val else None,
            progress=progress,
            should_stop=should_stop,
            dropout=self.dropout,
        )

    @torch.no_grad()
    def predict(self, x: np.ndarray) -> np.ndarray:
        out, _ = self.net(torch.from_numpy(x)[None], self.net.initial_state(1))
        if self.classes:  # the most likely command
            return recurrent.COMMAND_VALUES[out[0].argmax(-1)].numpy()
        return (out[0] * SCALE).numpy()

    def initial_state(self) -> State:
        return self.net.initial_state(1)

    def drive(self, x: torch.Tensor, state: State) -> tuple[float, State]:
        y, state = self.net(x[:, None], state)
        if self.classes:  # the most likely command, already in degrees
            return float(COMMANDS.values[int(y.reshape(-1).argmax())]), state
        return float(y.reshape(-1)[0]) * SCALE, state


def build_head(spec: KindSpec, n_inputs: int, cfg: TrainCfg) -> Head:
    """The untrained network of a kind over `n_inputs` values, configured by `cfg`."""
    match spec.net:
        case "linear":
            return LinearHead(n_inputs)
        case "elman":
            r = cfg.rdl
            return RecurrentHead(
                ElmanRDL(n_inputs, r.hidden),
                r,
                dict(rdl=asdict(r)),  # sections are named after TrainCfg's fields
                standardize_inputs=r.standardize_inputs,
            )
        case "mlp_lstm":
            m = replace(cfg.mlp_lstm, memory=spec.memory)
            return RecurrentHead(
                MLPLSTM(n_inputs, m), m, dict(mlp_lstm=asdict(m)), standardize_inputs=False
            )
