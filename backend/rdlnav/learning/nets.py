"""The networks of the paper (section 3) and its MLP-LSTM baseline, each beside its config.

- Deep autoencoder 96-80-60-50-30-20-30-50-60-80-96: tanh in the first four encoder layers,
  logistic sigmoid in the 20-unit middle layer (the features are positive); the decoder mirrors
  it with tanh hidden layers and a linear output (the inputs are standardised).
- Basic SDL: [20 encoder features, 4 expert features] -> one linear unit, least squares.
- RDL: the same 24 values -> an Elman layer of 24 logistic units
  s_k = sigmoid(W_rec s_{k-1} + W_v v_k + b) -> one linear unit, trained by BPTT.
- MLP-LSTM: the 96-value depth grid -> a small MLP -> an LSTM -> one linear unit.
- MLP (no memory), our ablation: the MLP-LSTM with its LSTM replaced by a feedforward tanh
  layer of the same width, trained the same way; whatever it does as well as the MLP-LSTM
  needs no memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import torch
from torch import nn

N_COMMANDS = 3  # {-20, 0, +30}: the classes of a classifying output layer
SCALE = 30.0  # a regressing output is a command in units of 30 degrees

__all__ = [
    "Autoencoder",
    "AutoencoderCfg",
    "ElmanRDL",
    "Encoder",
    "MLPLSTM",
    "MLPLSTMCfg",
    "RDLCfg",
    "SCALE",
]


@dataclass(frozen=True, kw_only=True)
class AutoencoderCfg:
    """Layer widths from the input to the middle layer; the decoder mirrors them."""

    widths: tuple[int, ...] = (96, 80, 60, 50, 30, 20)
    epochs: int = 150
    batch_size: int = 128
    lr: float = 2e-3
    weight_decay: float = 0.0


class Encoder(nn.Module):
    """96 -> 80 -> 60 -> 50 -> 30 (tanh) -> 20 (logistic sigmoid)."""

    def __init__(self, widths: tuple[int, ...]) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            layers += [nn.Linear(a, b), nn.Sigmoid() if i == len(widths) - 2 else nn.Tanh()]
        self.net = nn.Sequential(*layers)
        self.widths = widths

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class Autoencoder(nn.Module):
    """The encoder and its mirror-image decoder; trained on depth grids alone (eq. 5)."""

    def __init__(self, cfg: AutoencoderCfg) -> None:
        super().__init__()
        self.encoder = Encoder(cfg.widths)
        rev = cfg.widths[::-1]
        layers: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(rev[:-1], rev[1:], strict=True)):
            layers.append(nn.Linear(a, b))
            if i < len(rev) - 2:
                layers.append(nn.Tanh())
        self.decoder = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder(x))


@dataclass(frozen=True, kw_only=True)
class RDLCfg:
    """The Elman layer (24 logistic units) and its BPTT schedule.

    Truncated BPTT: episodes are cut into windows of `window` steps; each window starts from
    the state the previous window of its episode ended in (detached), so memory spans whole
    episodes while gradients flow `window` steps back. With validation episodes, the weights of
    the epoch that did best on them are kept (early stopping).
    """

    hidden: int = 24
    epochs: int = 600
    window: int = 48
    lr: float = 1e-2
    # With 5,640 frames the Elman layer overfits within ~20 epochs at 1e-5 (validation loss
    # rising while training loss halves); 1e-3 kept validation improving for ~470 epochs and
    # gave the lowest validation loss of 1e-5, 1e-3, 3e-3 and 1e-2.
    weight_decay: float = 1e-3
    clip_grad: float = 1.0
    # Standardise the 24 inputs (training-set mean and std) before the Elman layer: the
    # encoder's logistic features and the guideline positions have very different scales.
    standardize_inputs: bool = True
    # Training only: the share of windows in which the command-history inputs (previous
    # command, sum of the last five) are blanked to "no history", so that the Elman layer
    # learns turns from the frame instead of copying its previous command. On the Train
    # world's closed-loop runs, 0.5 cut the steps too far from the wall from 409 to 135 a run
    # (5 seeds), falls 2.6 and 2.8, too near 0 and 0.2 (docs/notes/rdl-straying.md).
    history_dropout: float = 0.5


class ElmanRDL(nn.Module):
    """s_k = sigmoid(W_rec s_{k-1} + W_v v_k + b); output = linear(s_k)  (eq. 6)."""

    def __init__(self, n_in: int, hidden: int) -> None:
        super().__init__()
        self.w_v = nn.Linear(n_in, hidden)
        self.w_rec = nn.Linear(hidden, hidden, bias=False)
        self.out = nn.Linear(hidden, 1)
        self.hidden = hidden

    @property
    def classes(self) -> bool:
        """False: one linear output unit, a command in units of SCALE degrees."""
        return False

    def initial_state(self, batch: int) -> torch.Tensor:
        return torch.zeros(batch, self.hidden)

    def step(self, v: torch.Tensor, s: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        s = torch.sigmoid(self.w_rec(s) + self.w_v(v))
        return self.out(s).squeeze(-1), s

    def forward(self, v: torch.Tensor, s: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """v: (batch, time, n_in) -> outputs (batch, time) and the last state.

        The same function as `step` applied frame by frame, run as torch's tanh RNN (one C++
        loop instead of a Python one: about 2.4 times faster to train). With h = 2s - 1, the
        logistic unit sigmoid(z) = (1 + tanh(z / 2)) / 2 gives
        h_k = tanh(W_rec / 4 h_{k-1} + W_v / 2 v_k + b / 2 + W_rec 1 / 4),
        so the RNN's weights are computed from this layer's own parameters on every call and
        the gradients reach them; the weights saved and the state carried are the Elman
        layer's. The two agree to float rounding (tests/learning/test_nets.py).
        """
        w_rec, w_v, b = self.w_rec.weight, self.w_v.weight, self.w_v.bias
        # torch.rnn_tanh is what nn.RNN runs; its weights: input, hidden, input bias, hidden bias.
        weights = [w_v / 2, w_rec / 4, b / 2 + w_rec.sum(dim=1) / 4, torch.zeros_like(b)]
        h, h_last = torch.rnn_tanh(
            v, (2 * s - 1)[None], weights, True, 1, 0.0, self.training, False, True
        )
        return self.out((h + 1) / 2).squeeze(-1), (h_last[0] + 1) / 2


@dataclass(frozen=True, kw_only=True)
class MLPLSTMCfg:
    """Paper Fig. 7: depth grid -> MLP -> LSTM -> output, trained end to end.

    `output="classes"` is the paper's baseline (section 4: "in the output layer, each
    combination of actions in the task has one unit"): one logit per command of {-20, 0, +30},
    cross-entropy, the most likely command drives. `"regression"` is one linear unit trained
    like RDL's, kept for comparison (and for models saved with it).
    """

    output: Literal["classes", "regression"] = "classes"
    mlp: tuple[int, ...] = (64, 32)
    lstm: int = 32
    memory: bool = True  # False: a feedforward layer of `lstm` units instead (the ablation)
    epochs: int = 200
    window: int = 48
    lr: float = 3e-3
    weight_decay: float = 1e-5
    clip_grad: float = 1.0


class MLPLSTM(nn.Module):
    """An MLP over the 96-value grid, an LSTM layer, and a linear output unit."""

    def __init__(self, n_in: int, cfg: MLPLSTMCfg) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = n_in
        for w in cfg.mlp:
            layers += [nn.Linear(width, w), nn.Tanh()]
            width = w
        self.mlp = nn.Sequential(*layers)
        self.memory = cfg.memory
        if cfg.memory:
            self.lstm = nn.LSTM(width, cfg.lstm, batch_first=True)
        else:  # the same width without a state: each step sees its own frame only
            self.feedforward = nn.Sequential(nn.Linear(width, cfg.lstm), nn.Tanh())
        self.output = cfg.output
        self.out = nn.Linear(cfg.lstm, N_COMMANDS if self.classes else 1)
        self.hidden = cfg.lstm

    @property
    def classes(self) -> bool:
        """True: one logit per command; False: one linear unit, in units of SCALE degrees."""
        return self.output == "classes"

    def initial_state(self, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.zeros(1, batch, self.hidden), torch.zeros(1, batch, self.hidden)

    def forward(
        self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor]
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """x: (batch, time, n_in) -> (batch, time, 3) logits, or (batch, time) outputs.

        Without memory the state passes through untouched (it stays zero)."""
        if self.memory:
            h, state = self.lstm(self.mlp(x), state)
        else:
            h = self.feedforward(self.mlp(x))
        out = self.out(h)
        return (out if self.classes else out.squeeze(-1)), state
