"""A reproduction's results document (results.json): every run without its path, Table I,
the claim, the data, the models, the figures, timings and the machine it ran on."""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from rdlnav._numerics import PINS, cpu_model, cpu_signature, numpy_simd
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import PAPER, check_claim, table_one

__all__ = ["environment", "results_document", "strip_path"]

Runs = Mapping[str, Sequence[dict[str, Any]]]


def environment() -> dict[str, Any]:
    """The versions and machine the numbers came from."""
    import mujoco
    import numpy
    import torch

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": cpu_model(),
        "cpu_signature": cpu_signature(),
        "cpu_count": os.cpu_count(),
        # The instruction sets torch's and NumPy's kernels ran on, and the pins that chose them
        # (_numerics.py).
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "numpy_simd": numpy_simd(),
        "cpu_kernel_pins": {name: os.environ[name] for name in PINS if name in os.environ},
        "torch": torch.__version__,
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
    }


def results_document(
    config: dict[str, Any],
    by_controller: Runs,
    *,
    data: dict[str, int],
    models: Sequence[dict[str, Any]],
    figures: dict[str, str],
    timings: dict[str, float],
    group: str,
) -> dict[str, Any]:
    """results.json: every run without its path, the table, the claim, how it was made."""
    table = table_one(by_controller)
    return {
        "controllers": {
            k: {"runs": [strip_path(r) for r in runs], **summarize(runs)}
            for k, runs in by_controller.items()
        },
        "paper": PAPER,
        "table": table,
        "claim": check_claim(table),
        "config": config,
        "data": data,
        "models": [{k: v for k, v in m.items() if k != "path"} for m in models],
        "figures": figures,
        "timings_s": timings,
        "environment": environment(),
        "group": group,
        "created_at": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def strip_path(run: Mapping[str, Any]) -> dict[str, Any]:
    """A run without its path (the figures have drawn it; the document stays small)."""
    return {k: v for k, v in run.items() if k != "path"}
