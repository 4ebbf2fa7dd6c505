"""Grid previews: the newest autoencoder for the running feature layout, loaded once, and its
reconstruction of one depth grid (the labeler shows it beside the grid). An autoencoder whose
files are damaged is passed over for the next newest."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from rdlnav.learning.inputs import N_GRID
from rdlnav.learning.nets import Autoencoder, AutoencoderCfg
from rdlnav.learning.registry import (
    ModelError,
    ModelRecord,
    current_layout,
    list_models,
    load_weights,
    require,
    require_vector,
    require_widths,
)

__all__ = ["AutoencoderPreview", "latest_autoencoder"]


@dataclass(frozen=True, kw_only=True)
class AutoencoderPreview:
    """A registered autoencoder, loaded for reconstructing grids."""

    record: ModelRecord
    net: Autoencoder
    mean: np.ndarray  # the grid normalisation it was trained with
    std: np.ndarray

    @torch.no_grad()
    def reconstruct(self, grid: np.ndarray) -> np.ndarray:
        """The autoencoder's reconstruction of one float32 grid, in the grid's units."""
        z = torch.from_numpy(((grid - self.mean) / self.std)[None])
        return self.net(z)[0].numpy() * self.std + self.mean


log = logging.getLogger(__name__)
# Loaded autoencoders, and the reason one could not be loaded (logged once).
_CACHE: dict[tuple[str, str], AutoencoderPreview | ModelError] = {}


def latest_autoencoder(models_dir: Path) -> AutoencoderPreview | None:
    """The newest autoencoder in `models_dir` for the running feature layout that loads, or
    None."""
    layout = current_layout()["hash"]
    for rec in list_models(models_dir, kind="autoencoder"):
        if rec.layout.get("hash") != layout:
            continue
        key = (rec.id, rec.path)
        if key not in _CACHE:
            try:
                _CACHE[key] = _load(rec)
            except ModelError as e:
                log.warning("grid previews: passing over autoencoder %s: %s", rec.id, e)
                _CACHE[key] = e
        found = _CACHE[key]
        if isinstance(found, AutoencoderPreview):
            return found
    return None


def _load(rec: ModelRecord) -> AutoencoderPreview:
    """An autoencoder whose config, normalisation and weights fit one another."""
    widths = require_widths(rec, require(rec, "config.autoencoder.widths", (list, tuple)), N_GRID)
    mean, std = (require_vector(rec, f"normalisation.{k}", N_GRID) for k in _STATS)
    cfg = AutoencoderCfg(widths=widths)
    tensors = load_weights(
        rec, {f"{name}.": lambda name=name: getattr(Autoencoder(cfg), name) for name in _PARTS}
    )
    net = Autoencoder(cfg)
    for name, part in (("encoder", net.encoder), ("decoder", net.decoder)):
        prefix = f"{name}."
        part.load_state_dict(
            {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}
        )
    net.eval()
    return AutoencoderPreview(record=rec, net=net, mean=mean, std=std)


_PARTS = ("encoder", "decoder")
_STATS = ("grid_mean", "grid_std")
