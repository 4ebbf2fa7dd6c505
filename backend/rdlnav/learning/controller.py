"""A trained model as a Controller: the same perception features in, a command out."""

from __future__ import annotations

from pathlib import Path
from typing import get_args

import numpy as np
import torch

from rdlnav.control import COMMANDS, OutputMode
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.heads import build_head
from rdlnav.learning.inputs import N_GRID, InputPath, frozen_encoder
from rdlnav.learning.kinds import KINDS, KindSpec
from rdlnav.learning.nets import Encoder
from rdlnav.learning.registry import (
    ModelError,
    ModelRecord,
    load_record,
    load_weights,
    require,
    require_vector,
    require_widths,
)
from rdlnav.sim import Observation

__all__ = ["LearnedController", "load_controller"]


class LearnedController:
    """Drives with any learned controller (a kind of KINDS); keeps the recurrent state."""

    def __init__(self, record: ModelRecord, *, mode: OutputMode | None = None) -> None:
        spec = KINDS.get(record.kind)
        if spec is None:
            raise ModelError(f"model {record.id} is a {record.kind}, not a controller")
        record.check_layout()
        self.record = record
        self.name = f"model:{record.id}"
        self.mode: OutputMode = mode or _output_mode(record)
        cfg = TrainCfg.from_saved(record.config)
        n_inputs = require(record, "config.n_inputs", int)
        tensors = _tensors(record, spec, cfg, n_inputs)
        encoder = frozen_encoder(cfg.autoencoder.widths, tensors) if spec.uses_encoder else None
        self._inputs = _input_path(record, spec, encoder, n_inputs)
        self._head = build_head(spec, n_inputs, cfg)
        prefix = "head."
        self._head.net.load_state_dict(
            {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}
        )
        self._head.net.eval()
        self.reset()

    def reset(self) -> None:
        """Forget the state: the next frame starts an episode."""
        self._state = self._head.initial_state()

    @torch.no_grad()
    def raw_output(self, features: np.ndarray) -> float:
        """The network's real-valued output in degrees for one feature vector."""
        x = torch.from_numpy(self._inputs(features[None]))
        y, self._state = self._head.drive(x, self._state)
        return y

    def act(self, obs: Observation) -> float:
        """The command for this frame, snapped or continuous as the output mode says."""
        return COMMANDS.apply(self.raw_output(obs.features.vector.astype(np.float32)), self.mode)


def _output_mode(record: ModelRecord) -> OutputMode:
    """The output mode the model was trained for ("snap" for a model that names none)."""
    mode = record.config.get("output_mode", "snap")
    if mode not in get_args(OutputMode):
        raise ModelError(
            f"{record.path}/model.json: 'config.output_mode' is {mode!r}, not one of "
            f"{', '.join(get_args(OutputMode))}"
        )
    return mode


def _tensors(
    record: ModelRecord, spec: KindSpec, cfg: TrainCfg, n_inputs: int
) -> dict[str, torch.Tensor]:
    """The model's weights, once the head's and (for a kind with an encoder) the encoder's
    are those of the networks that its config builds."""
    parts = {"head.": lambda: build_head(spec, n_inputs, cfg).net}
    if spec.uses_encoder:
        widths = require_widths(record, cfg.autoencoder.widths, N_GRID)
        parts["encoder."] = lambda: Encoder(widths)
    return load_weights(record, parts)


def _input_path(
    record: ModelRecord, spec: KindSpec, encoder: Encoder | None, n_inputs: int
) -> InputPath:
    """The model's input path, once its normalisation fits the grid and the network."""
    for k in ("grid_mean", "grid_std"):
        require_vector(record, f"normalisation.{k}", N_GRID)
    path = InputPath.from_normalisation(
        record.normalisation, encoder=encoder, expert_features=spec.uses_expert_features
    )
    if path.n_inputs != n_inputs:
        raise ModelError(
            f"{record.path}/model.json: 'config.n_inputs' is {n_inputs}, but its inputs are "
            f"{path.n_inputs} values"
        )
    for k in ("input_mean", "input_std"):
        if k in record.normalisation:
            require_vector(record, f"normalisation.{k}", n_inputs)
    return path


def load_controller(
    ref: str | Path,
    models_dir: Path,
    *,
    mode: OutputMode | None = None,
    allow_paths: bool = True,
) -> LearnedController:
    """A controller from a model id or (with allow_paths) a model folder's path."""
    return LearnedController(load_record(ref, models_dir, allow_paths=allow_paths), mode=mode)
