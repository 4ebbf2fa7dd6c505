"""The model registry: trained autoencoders and controllers, newest first."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from fastapi import APIRouter, HTTPException

from rdlnav.api.deps import ModelsDirDep
from rdlnav.learning import ModelError, list_models, load_record

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.get("/models")
def models(models_dir: ModelsDirDep, kind: str | None = None) -> list[dict[str, Any]]:
    """Registered models (of one kind, with `kind`), newest first."""
    return [asdict(r) for r in list_models(models_dir, kind)]


@router.get("/models/{model_id}")
def model(model_id: str, models_dir: ModelsDirDep) -> dict[str, Any]:
    """One registered model's record: config, layout, normalisation, dataset, metrics."""
    try:
        return asdict(load_record(model_id, models_dir, allow_paths=False))
    except ModelError as e:
        raise HTTPException(404, str(e)) from None
