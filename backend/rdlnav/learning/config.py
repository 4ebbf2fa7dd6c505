"""The configuration of one training run, one dataclass that the CLI, the API, jobs and the
reproduction all build."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import Any

from rdlnav.control import OutputMode
from rdlnav.learning.kinds import METHOD, ControllerKind
from rdlnav.learning.nets import AutoencoderCfg, MLPLSTMCfg, RDLCfg

__all__ = ["TrainCfg"]

# The keys of from_params that set a field of the same name.
_FLAT = ("controller", "episodes", "autoencoder_episodes", "autoencoder_id", "output_mode")


@dataclass(frozen=True, kw_only=True)
class TrainCfg:
    """One training run. The paper's values are the defaults of the nested configs."""

    controller: ControllerKind = METHOD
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

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> TrainCfg:
        """A run from the flat keys that a job or a form carries.

        Keys: controller, episodes, autoencoder_episodes, autoencoder_id, seed, output_mode,
        epochs (the Elman layer's and the MLP-LSTM's) and autoencoder_epochs. A key that is
        missing or None keeps its default; so does an epochs value of 0.
        """
        given = {k: v for k, v in params.items() if v is not None}
        flat = {k: given[k] for k in _FLAT if k in given}
        if "seed" in given:
            flat["seed"] = int(given["seed"])
        cfg = cls(**flat)
        if given.get("epochs"):
            n = int(given["epochs"])
            cfg = replace(
                cfg, rdl=replace(cfg.rdl, epochs=n), mlp_lstm=replace(cfg.mlp_lstm, epochs=n)
            )
        if given.get("autoencoder_epochs"):
            n = int(given["autoencoder_epochs"])
            cfg = replace(cfg, autoencoder=replace(cfg.autoencoder, epochs=n))
        return cfg

    @classmethod
    def from_saved(cls, config: Mapping[str, Any]) -> TrainCfg:
        """The nets' configs that a model's config records, read field by field.

        Fields and sections it lacks keep their defaults, except that an MLP-LSTM saved before
        its output layer could classify has one linear output unit.
        """
        sections = dict(config)
        if isinstance(sections.get("mlp_lstm"), dict):
            sections["mlp_lstm"] = {"output": "regression"} | sections["mlp_lstm"]
        cfg = cls()
        nested = {
            f.name: _restore(getattr(cfg, f.name), sections[f.name])
            for f in fields(cls)
            if is_dataclass(getattr(cfg, f.name)) and isinstance(sections.get(f.name), dict)
        }
        return replace(cfg, **nested)


def _restore(default: Any, saved: Mapping[str, Any]) -> Any:
    known = {f.name for f in fields(default)}
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in saved.items() if k in known}
    return replace(default, **values)
