"""Models that come with the project: copied from models/shipped/ into the models folder, so
a new user has a trained RDL (and its baselines) to watch before recording anything."""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

from rdlnav.learning.registry import ModelError, list_models

__all__ = ["install_shipped"]

log = logging.getLogger(__name__)


def install_shipped(models_dir: Path, shipped_dir: Path) -> list[str]:
    """Copy each shipped model that `models_dir` lacks into it; the ids copied.

    A folder in `models_dir` with the same id is left as it is (the user's own copy wins).
    """
    if not shipped_dir.is_dir() or shipped_dir.resolve() == models_dir.resolve():
        return []
    copied = []
    for record in list_models(shipped_dir):
        if not record.shipped:
            raise ModelError(f"{record.path}: in {shipped_dir} but not marked shipped")
        target = models_dir / record.id
        if target.exists():
            continue
        models_dir.mkdir(parents=True, exist_ok=True)
        shutil.copytree(record.path, target)
        copied.append(record.id)
    if copied:
        log.info("installed the shipped models %s into %s", ", ".join(copied), models_dir)
    return copied
