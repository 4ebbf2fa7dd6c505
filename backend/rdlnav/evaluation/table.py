"""The paper's Table I: controllers as columns, failures as rows, mean and spread over runs."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = [
    "ABLATIONS",
    "CONTROLLERS",
    "LABELS",
    "PAPER",
    "ROWS",
    "check_claim",
    "markdown_table",
    "pool_runs",
    "table_one",
]

CONTROLLERS = ("sdl", "rdl", "mlp-lstm")  # the paper's
# Ours: the MLP-LSTM without its LSTM, to test whether memory is needed, and RDL without its
# autoencoder (the grid straight into the Elman layer), to test what the encoder costs.
ABLATIONS = ("mlp", "rdl-grid")
LABELS = {
    "sdl": "Basic SDL",
    "rdl": "RDL",
    "mlp-lstm": "MLP-LSTM",
    "mlp": "MLP (no memory)",
    "rdl-grid": "RDL without autoencoder",
    "expert": "Expert",
}
ROWS = {  # every key of rdlnav.sim.failures.FAILURE_KEYS, the paper's two first
    "falling": "Falling and losing balance",
    "too_near_wall": "Too near to wall",
    "lost_trajectory": "Lost trajectory",
    "no_visible_trajectory": "No visible trajectory (steps)",
    "too_far_wall": "Too far from wall (steps)",
}
# Table I of the paper: mean failures per run on its Test world (SPEC section 4).
PAPER: dict[str, dict[str, float]] = {
    "sdl": {"falling": 13.0, "too_near_wall": 13.0},
    "rdl": {"falling": 1.6, "too_near_wall": 10.6},
    "mlp-lstm": {"falling": 15.4, "too_near_wall": 73.2},
}


def _stats(values: Sequence[float]) -> dict[str, float]:
    n = len(values)
    mean = sum(values) / n if n else 0.0
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return {"mean": round(mean, 3), "std": round(std, 3), "n": n}


def pool_runs(evaluations: Iterable[Mapping[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Every run of the given evaluations, grouped by controller kind."""
    out: dict[str, list[dict[str, Any]]] = {}
    for ev in evaluations:
        out.setdefault(ev["controller"], []).extend(ev["runs"])
    return out


def table_one(runs_by_controller: Mapping[str, Sequence[Mapping[str, Any]]]) -> dict[str, Any]:
    """Mean and sample standard deviation of each failure per run, with the paper's values."""
    order = [c for c in (*CONTROLLERS, *ABLATIONS, "expert") if c in runs_by_controller]
    order += sorted(set(runs_by_controller) - set(order))
    rows = []
    for key in ROWS:  # the paper's two rows first, then ours
        cells = {}
        for c in order:
            cell: dict[str, Any] = _stats([r["failures"][key] for r in runs_by_controller[c]])
            cell["paper"] = PAPER.get(c, {}).get(key)
            cells[c] = cell
        rows.append({"key": key, "label": ROWS[key], "cells": cells})
    return {
        "columns": [{"key": c, "label": LABELS.get(c, c)} for c in order],
        "rows": rows,
        "runs": {c: len(runs_by_controller[c]) for c in order},
    }


def check_claim(table: Mapping[str, Any]) -> dict[str, Any]:
    """Does RDL fall less than SDL and MLP-LSTM beyond the spread, and not near the wall more?

    "Beyond the spread" means the mean +- one standard deviation intervals over runs do not
    overlap: mean(other) - mean(RDL) > std(other) + std(RDL). "Not worse near the wall" means
    RDL's mean too-near count is within the other controller's own run-to-run spread above its
    mean: mean(RDL) <= mean(other) + std(other). RDL's own spread never excuses it.
    """
    cells = {r["key"]: r["cells"] for r in table["rows"]}
    if not all(c in cells["falling"] for c in CONTROLLERS):
        return {"holds": None, "checks": [], "why": "needs evaluations of sdl, rdl and mlp-lstm"}
    checks = []
    rdl_f, rdl_n = cells["falling"]["rdl"], cells["too_near_wall"]["rdl"]
    for other in ("sdl", "mlp-lstm"):
        o_f, o_n = cells["falling"][other], cells["too_near_wall"][other]
        margin = o_f["mean"] - rdl_f["mean"]
        spread = o_f["std"] + rdl_f["std"]
        checks.append(
            {
                "check": f"RDL falls less than {LABELS[other]} beyond the spread",
                "holds": margin > spread,
                "detail": f"{LABELS[other]} {o_f['mean']:.1f}+-{o_f['std']:.1f} vs RDL "
                f"{rdl_f['mean']:.1f}+-{rdl_f['std']:.1f}: margin {margin:.1f}, "
                f"spread {spread:.1f}",
            }
        )
        excess = rdl_n["mean"] - o_n["mean"]
        allowed = o_n["std"]
        checks.append(
            {
                "check": f"RDL not worse than {LABELS[other]} on too near to wall",
                "holds": excess <= allowed,
                "detail": f"{LABELS[other]} {o_n['mean']:.1f}+-{o_n['std']:.1f} vs RDL "
                f"{rdl_n['mean']:.1f}+-{rdl_n['std']:.1f}",
            }
        )
    return {"holds": all(c["holds"] for c in checks), "checks": checks}


def _fmt(cell: Mapping[str, Any]) -> str:
    return f"{cell['mean']:.1f} ± {cell['std']:.1f}"


def markdown_table(table: Mapping[str, Any]) -> str:
    """Our Table I beside the paper's, as Markdown."""
    cols = table["columns"]
    head = "| failure (mean ± std per run) | " + " | ".join(
        f"{c['label']} (ours) | {c['label']} (paper)"
        if c["key"] in PAPER
        else f"{c['label']} (ours)"
        for c in cols
    )
    n_cells = sum(2 if c["key"] in PAPER else 1 for c in cols)
    lines = [head + " |", "|---|" + "---|" * n_cells]
    for row in table["rows"]:
        cells = []
        for c in cols:
            cell = row["cells"][c["key"]]
            cells.append(_fmt(cell))
            if c["key"] in PAPER:
                cells.append("—" if cell["paper"] is None else f"{cell['paper']:g}")
        lines.append(f"| {row['label']} | " + " | ".join(cells) + " |")
    runs = ", ".join(f"{c['label']} {table['runs'][c['key']]}" for c in cols)
    lines.append("")
    lines.append(f"Runs per controller: {runs}.")
    return "\n".join(lines)
