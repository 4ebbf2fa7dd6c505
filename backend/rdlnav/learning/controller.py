"""A trained model as a Controller: the same perception features in, a command out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from rdlnav.control import COMMANDS, OutputMode
from rdlnav.learning.kinds import KINDS
from rdlnav.learning.nets import MLPLSTM, ElmanRDL, Encoder, MLPLSTMCfg
from rdlnav.learning.registry import ModelError, ModelRecord, load_record, load_tensors
from rdlnav.sim import Observation

__all__ = ["LearnedController", "load_controller"]

N_GRID = 96


def _part(tensors: dict[str, torch.Tensor], prefix: str) -> dict[str, torch.Tensor]:
    return {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}


class LearnedController:
    """Drives with any learned controller (CONTROLLER_KINDS); keeps the recurrent state."""

    def __init__(self, record: ModelRecord, *, mode: OutputMode | None = None) -> None:
        if record.kind not in KINDS:
            raise ModelError(f"model {record.id} is a {record.kind}, not a controller")
        record.check_layout()
        self.record = record
        self.name = f"model:{record.id}"
        self.mode: OutputMode = mode or record.config.get("output_mode", "snap")
        self.scale = float(record.config.get("scale_deg", 30.0))
        tensors = load_tensors(record)
        self._mean = np.array(record.normalisation["grid_mean"], np.float32)
        self._std = np.array(record.normalisation["grid_std"], np.float32)
        norm = record.normalisation
        self._in_norm = (
            (
                torch.tensor(norm["input_mean"], dtype=torch.float32)[None],
                torch.tensor(norm["input_std"], dtype=torch.float32)[None],
            )
            if "input_mean" in norm
            else None
        )
        self._encoder: Encoder | None = None
        spec = KINDS[record.kind]
        if spec.uses_encoder:
            self._encoder = Encoder(tuple(record.config["autoencoder"]["widths"]))
            self._encoder.load_state_dict(_part(tensors, "encoder."))
            self._encoder.eval()
        n_in = int(record.config["n_inputs"])
        if spec.net == "linear":
            self._net: torch.nn.Module = torch.nn.Linear(n_in, 1)
        elif spec.net == "elman":
            self._net = ElmanRDL(n_in, int(record.config["rdl"]["hidden"]))
        else:
            cfg = record.config["mlp_lstm"]
            self._net = MLPLSTM(
                n_in,
                MLPLSTMCfg(
                    mlp=tuple(cfg["mlp"]),
                    lstm=cfg["lstm"],
                    output=cfg.get("output", "regression"),  # older models: one linear unit
                    memory=cfg.get("memory", True),
                ),
            )
        self._net.load_state_dict(_part(tensors, "head."))
        self._net.eval()
        self.reset()

    def reset(self) -> None:
        init = getattr(self._net, "initial_state", None)
        self._state = init(1) if init else None

    @torch.no_grad()
    def raw_output(self, features: np.ndarray) -> float:
        """The network's real-valued output in degrees for one feature vector."""
        grid = torch.from_numpy(((features[:N_GRID] - self._mean) / self._std)[None])
        x = grid if self._encoder is None else self._encoder(grid)
        if KINDS[self.record.kind].uses_expert_features:  # the expert features join the grid's
            x = torch.cat([x, torch.from_numpy(features[None, N_GRID:])], 1)
        if self._in_norm is not None:
            x = (x - self._in_norm[0]) / self._in_norm[1]
        if isinstance(self._net, ElmanRDL):
            y, self._state = self._net.step(x, self._state)
        elif isinstance(self._net, MLPLSTM):
            y, self._state = self._net(x[:, None], self._state)
            if self._net.classes:  # the most likely command, already in degrees
                return float(COMMANDS.values[int(y.reshape(-1).argmax())])
        else:
            y = self._net(x)
        return float(y.reshape(-1)[0]) * self.scale

    def act(self, obs: Observation) -> float:
        return COMMANDS.apply(self.raw_output(obs.features.vector.astype(np.float32)), self.mode)


def load_controller(
    ref: str | Path, models_dir: Path, *, mode: OutputMode | None = None
) -> LearnedController:
    """A controller from a model id or path."""
    return LearnedController(load_record(ref, models_dir), mode=mode)
