"""Models that come with the project: copied from models/shipped/ into the models folder, so
a new user has a trained RDL (and its baselines) to watch before recording anything."""

from __future__ import annotations

import json
import logging
import os
import shutil
from pathlib import Path

from rdlnav.learning.registry import ModelError, list_models

__all__ = ["install_shipped"]

log = logging.getLogger(__name__)


def install_shipped(models_dir: Path, shipped_dir: Path) -> list[str]:
    """Copy each shipped model that `models_dir` lacks into it; the ids copied.

    A folder in `models_dir` with the same id is left as it is (the user's own copy wins). A
    model an older version shipped, no longer in `shipped_dir`, stays but is no longer marked
    shipped (its card stays): only what comes with this version carries the badge.
    """
    if not shipped_dir.is_dir() or shipped_dir.resolve() == models_dir.resolve():
        return []
    current = list_models(shipped_dir)
    for record in current:
        if not record.shipped:
            raise ModelError(f"{record.path}: in {shipped_dir} but not marked shipped")
    if current:  # an empty shipped folder says nothing about what is no longer shipped
        _retire(models_dir, {r.id for r in current})
    copied = []
    for record in current:
        target = models_dir / record.id
        if target.exists():
            continue
        models_dir.mkdir(parents=True, exist_ok=True)
        shutil.copytree(record.path, target)
        copied.append(record.id)
    if copied:
        log.info("installed the shipped models %s into %s", ", ".join(copied), models_dir)
    return copied


def _retire(models_dir: Path, current: set[str]) -> None:
    """Unmark the copies of models an older version shipped (model.json rewritten whole)."""
    if not models_dir.is_dir():
        return
    for record in list_models(models_dir):
        if not record.shipped or record.id in current:
            continue
        folder = Path(record.path)
        tmp = folder / f"model.json.{os.getpid()}.tmp"
        try:
            data = json.loads((folder / "model.json").read_text()) | {"shipped": False}
            tmp.write_text(json.dumps(data, indent=2))
            tmp.replace(folder / "model.json")
        except OSError as e:  # a read-only models folder: the badge stays, the server starts
            log.warning("cannot unmark %s, shipped by an older version: %s", record.id, e)
            continue
        log.info("model %s was shipped by an older version: no longer marked shipped", record.id)
