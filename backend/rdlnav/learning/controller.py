"""A trained model as a Controller: the same perception features in, a command out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from rdlnav.control import COMMANDS, OutputMode
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.heads import build_head
from rdlnav.learning.inputs import InputPath, frozen_encoder
from rdlnav.learning.kinds import KINDS
from rdlnav.learning.registry import ModelError, ModelRecord, load_record, load_tensors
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
        self.mode: OutputMode = mode or record.config.get("output_mode", "snap")
        tensors = load_tensors(record)
        cfg = TrainCfg.from_saved(record.config)
        encoder = frozen_encoder(cfg.autoencoder.widths, tensors) if spec.uses_encoder else None
        self._inputs = InputPath.from_normalisation(
            record.normalisation, encoder=encoder, expert_features=spec.uses_expert_features
        )
        self._head = build_head(spec, int(record.config["n_inputs"]), cfg)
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


def load_controller(
    ref: str | Path, models_dir: Path, *, mode: OutputMode | None = None
) -> LearnedController:
    """A controller from a model id or path."""
    return LearnedController(load_record(ref, models_dir), mode=mode)
