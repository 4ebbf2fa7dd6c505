"""From perception's feature vectors to a controller's inputs, one path for training and driving.

The depth grid is standardised with its training-set statistics and, for the kinds with an
autoencoder, replaced by the frozen encoder's features; the expert features join it for the
kinds that use them; the Elman layer's inputs are standardised once more.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch

from rdlnav.learning.nets import Encoder
from rdlnav.learning.recurrent import InputDropout
from rdlnav.perception import FEATURE_NAMES, PerceptionCfg

__all__ = [
    "HISTORY_FEATURES",
    "N_EXPERT",
    "N_GRID",
    "InputPath",
    "frozen_encoder",
    "grid_normalisation",
    "history_dropout",
]

N_GRID = PerceptionCfg().n_depth  # the depth grid's values lead the feature vector
N_EXPERT = len(FEATURE_NAMES) - N_GRID  # the expert features follow them
HISTORY_FEATURES = ("prev_command", "sum_last_commands")  # 0 when no command has been applied


def grid_normalisation(grids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-value mean and standard deviation (never zero) of depth grids."""
    mean = grids.mean(axis=0)
    std = grids.std(axis=0) + 1e-4
    return mean.astype(np.float32), std.astype(np.float32)


def frozen_encoder(widths: tuple[int, ...], tensors: Mapping[str, torch.Tensor]) -> Encoder:
    """The encoder stored under "encoder." in `tensors`, frozen and in eval mode."""
    enc = Encoder(tuple(widths))
    prefix = "encoder."
    enc.load_state_dict({k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)})
    enc.requires_grad_(False)  # frozen: the paper reuses the trained encoder as is
    return enc.eval()


@dataclass(frozen=True, kw_only=True, eq=False)
class InputPath:
    """What a controller kind makes of feature vectors, with the statistics it was fitted on."""

    grid_mean: np.ndarray
    grid_std: np.ndarray
    encoder: Encoder | None = None
    expert_features: bool = True
    input_mean: np.ndarray | None = None
    input_std: np.ndarray | None = None

    @classmethod
    def from_normalisation(
        cls, norm: Mapping[str, Any], *, encoder: Encoder | None, expert_features: bool
    ) -> InputPath:
        """The path whose statistics a model record's normalisation holds."""
        stats = {k: np.array(norm[k], np.float32) for k in _STATS if k in norm}
        return cls(encoder=encoder, expert_features=expert_features, **stats)

    @property
    def n_inputs(self) -> int:
        """How many values a frame gives the network."""
        n = N_GRID if self.encoder is None else self.encoder.widths[-1]
        return n + (N_EXPERT if self.expert_features else 0)

    def unstandardised(self, features: np.ndarray) -> np.ndarray:
        """(T, features) -> (T, n_inputs), before the inputs' own standardisation."""
        x = ((features[:, :N_GRID] - self.grid_mean) / self.grid_std).astype(np.float32)
        if self.encoder is not None:
            with torch.no_grad():
                x = self.encoder(torch.from_numpy(x)).numpy()
        if not self.expert_features:
            return x
        return np.concatenate([x, features[:, N_GRID:]], axis=1).astype(np.float32)

    def __call__(self, features: np.ndarray) -> np.ndarray:
        """(T, features) -> (T, n_inputs): the network's inputs, one row a frame."""
        x = self.unstandardised(features)
        if self.input_mean is None or self.input_std is None:
            return x
        return ((x - self.input_mean) / self.input_std).astype(np.float32)

    def standardised_on(self, episodes: list[np.ndarray]) -> InputPath:
        """This path, its inputs standardised with their statistics over `episodes`' frames."""
        x = np.concatenate([self.unstandardised(f) for f in episodes])
        return replace(self, input_mean=x.mean(axis=0), input_std=np.maximum(x.std(axis=0), 1e-3))

    def normalisation(self) -> dict[str, list[float]]:
        """The statistics as a model record keeps them."""
        stats = {k: getattr(self, k) for k in _STATS}
        return {k: v.tolist() for k, v in stats.items() if v is not None}


_STATS = ("grid_mean", "grid_std", "input_mean", "input_std")


def history_dropout(path: InputPath, p: float) -> InputDropout | None:
    """Blanking of the command-history inputs of `path` to their value with no history (a
    command of 0), in a share `p` of the training windows; None when p is 0 or there are none."""
    if p <= 0 or not path.expert_features:
        return None
    expert = list(FEATURE_NAMES[N_GRID:])
    columns = tuple(path.n_inputs - N_EXPERT + expert.index(name) for name in HISTORY_FEATURES)
    zero = np.zeros((1, len(FEATURE_NAMES)), np.float32)
    fill = path(zero)[0] if path.input_mean is not None else np.zeros(path.n_inputs)
    return InputDropout(columns=columns, fill=tuple(float(fill[c]) for c in columns), p=p)
