"""Grid previews: the newest autoencoder for the running feature layout, loaded once, and its
reconstruction of one depth grid (the labeler shows it beside the grid)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from rdlnav.learning.nets import Autoencoder, AutoencoderCfg
from rdlnav.learning.registry import ModelRecord, current_layout, list_models, load_tensors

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


_CACHE: dict[tuple[str, str], AutoencoderPreview] = {}


def latest_autoencoder(models_dir: Path) -> AutoencoderPreview | None:
    """The newest autoencoder in `models_dir` for the running feature layout, or None."""
    layout = current_layout()["hash"]
    for rec in list_models(models_dir, kind="autoencoder"):
        if rec.layout.get("hash") != layout:
            continue
        key = (rec.id, rec.path)
        if key not in _CACHE:
            _CACHE[key] = _load(rec)
        return _CACHE[key]
    return None


def _load(rec: ModelRecord) -> AutoencoderPreview:
    net = Autoencoder(AutoencoderCfg(widths=tuple(rec.config["autoencoder"]["widths"])))
    tensors = load_tensors(rec)
    for name, part in (("encoder", net.encoder), ("decoder", net.decoder)):
        prefix = f"{name}."
        part.load_state_dict(
            {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}
        )
    net.eval()
    return AutoencoderPreview(
        record=rec,
        net=net,
        mean=np.array(rec.normalisation["grid_mean"], np.float32),
        std=np.array(rec.normalisation["grid_std"], np.float32),
    )
