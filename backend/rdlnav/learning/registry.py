"""The model registry: models/<id>/model.safetensors plus model.json; never a pickle.

model.json records what a model needs to be used correctly: its kind and config, the feature
layout (names and hash) and normalisation it was trained with, the dataset selection, metrics
and creation time. Loading refuses a model whose layout differs from the running perception.
"""

from __future__ import annotations

import json
import re
import secrets
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file

from rdlnav.perception import PerceptionCfg
from rdlnav.perception.features import feature_names

__all__ = [
    "ModelError",
    "ModelRecord",
    "current_layout",
    "list_models",
    "load_record",
    "load_tensors",
    "save_model",
]

_ID = re.compile(r"^[a-z0-9-]{1,80}$")


class ModelError(ValueError):
    """A model that cannot be found or used; the message says why."""


def current_layout(cfg: PerceptionCfg | None = None) -> dict[str, Any]:
    """The feature layout of the running perception code."""
    cfg = cfg or PerceptionCfg()
    return {"hash": cfg.layout_hash(), "names": feature_names(cfg)}


@dataclass(kw_only=True)
class ModelRecord:
    """The JSON side of a registered model."""

    id: str
    kind: str
    config: dict[str, Any]
    layout: dict[str, Any]
    normalisation: dict[str, Any]
    dataset: dict[str, Any]
    metrics: dict[str, Any] = field(default_factory=dict)
    created_at: str = field(default_factory=lambda: datetime.now(UTC).isoformat())
    autoencoder_id: str | None = None
    path: str = ""

    def check_layout(self, layout: dict[str, Any] | None = None) -> None:
        """Raise ModelError if the model was trained on another feature layout."""
        layout = layout or current_layout()
        if self.layout.get("hash") != layout["hash"]:
            theirs, ours = self.layout.get("names", []), layout["names"]
            diff = next(
                (
                    f"{i}: {a!r} != {b!r}"
                    for i, (a, b) in enumerate(zip(theirs, ours, strict=False))
                    if a != b
                ),
                f"{len(theirs)} vs {len(ours)} features",
            )
            raise ModelError(
                f"model {self.id} was trained on feature layout {self.layout.get('hash')}, but "
                f"this perception produces {layout['hash']} (first difference: {diff}); "
                f"retrain it on recordings made with the current perception"
            )


def _new_id(kind: str) -> str:
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    return f"{kind}-{stamp}-{secrets.token_hex(3)}"


def save_model(
    models_dir: Path, *, kind: str, tensors: dict[str, torch.Tensor], **meta: Any
) -> ModelRecord:
    """Write a new model and return its record."""
    record = ModelRecord(id=_new_id(kind), kind=kind, **meta)
    folder = models_dir / record.id
    folder.mkdir(parents=True, exist_ok=False)
    save_file(
        {k: v.detach().contiguous() for k, v in tensors.items()}, str(folder / "model.safetensors")
    )
    record.path = str(folder)
    (folder / "model.json").write_text(json.dumps(asdict(record), indent=2))
    return record


def load_record(ref: str | Path, models_dir: Path) -> ModelRecord:
    """A model by id (in models_dir) or by path to its folder or its model.json."""
    ref_s = str(ref)
    if _ID.match(ref_s) and (models_dir / ref_s).is_dir():
        folder = models_dir / ref_s
    else:
        p = Path(ref_s)
        folder = p.parent if p.name == "model.json" else p
        if not (folder / "model.json").is_file():
            known = ", ".join(r.id for r in list_models(models_dir)[:10]) or "none yet"
            raise ModelError(
                f"no model {ref_s!r} (an id in {models_dir} or a model folder); known: {known}"
            )
    try:
        data = json.loads((folder / "model.json").read_text())
        data["path"] = str(folder)
        return ModelRecord(**data)
    except (OSError, ValueError, TypeError) as e:
        raise ModelError(f"{folder}/model.json: cannot read: {e}") from None


def load_tensors(record: ModelRecord) -> dict[str, torch.Tensor]:
    """The weights of a model (safetensors only)."""
    path = Path(record.path) / "model.safetensors"
    if not path.is_file():
        raise ModelError(f"{path}: missing; a model is safetensors plus model.json")
    return load_file(str(path))


def list_models(models_dir: Path, kind: str | None = None) -> list[ModelRecord]:
    """Registered models, newest first."""
    out = []
    for j in models_dir.glob("*/model.json"):
        try:
            rec = load_record(j.parent, models_dir)
        except ModelError:
            continue
        if kind is None or rec.kind == kind:
            out.append(rec)
    return sorted(out, key=lambda r: r.created_at, reverse=True)
