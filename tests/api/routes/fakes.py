"""Model folders for route tests: an autoencoder with untrained weights, and damaged ones."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from rdlnav.learning import ModelRecord


def save_autoencoder(models_dir: Path, *, created_at: str | None = None) -> ModelRecord:
    """A working autoencoder of the default widths (untrained), registered in models_dir."""
    from rdlnav.learning.nets import Autoencoder, AutoencoderCfg
    from rdlnav.learning.registry import current_layout, save_model

    cfg = AutoencoderCfg()
    net = Autoencoder(cfg)
    tensors = {f"encoder.{k}": v for k, v in net.encoder.state_dict().items()}
    tensors |= {f"decoder.{k}": v for k, v in net.decoder.state_dict().items()}
    n = cfg.widths[0]
    return save_model(
        models_dir,
        kind="autoencoder",
        tensors=tensors,
        config={"autoencoder": asdict(cfg)},
        layout=current_layout(),
        normalisation={"grid_mean": [0.0] * n, "grid_std": [1.0] * n},
        dataset={},
        **({"created_at": created_at} if created_at else {}),
    )


def corrupt_weights(record: ModelRecord) -> None:
    """Overwrite the model's safetensors file with bytes that are not one."""
    (Path(record.path) / "model.safetensors").write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{bad")
