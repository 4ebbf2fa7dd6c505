"""Mean and sample standard deviation over runs: of one number, and of a whole evaluation."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from rdlnav.sim.failures import FAILURE_KEYS

__all__ = ["cell", "mean_std", "percent", "summarize"]

_TOTALS = ("distance_m", "steps", "pits_met")  # per-run numbers summarised beside the failures


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (n - 1): the spread between runs a claim is judged by."""
    n = len(values)
    if n == 0:
        return 0.0, 0.0
    mean = sum(values) / n
    var = sum((v - mean) ** 2 for v in values) / (n - 1) if n > 1 else 0.0
    return mean, math.sqrt(var)


def cell(values: Sequence[float]) -> dict[str, float]:
    """One cell of Table I: mean, spread and number of runs."""
    mean, std = mean_std(values)
    return {"mean": round(mean, 3), "std": round(std, 3), "n": len(values)}


def summarize(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Mean and sample standard deviation over runs of each failure count, the distance, the
    steps and (where every run has it) the pits met."""
    mean: dict[str, Any] = {"failures": {}}
    std: dict[str, Any] = {"failures": {}}
    for key in FAILURE_KEYS:
        m, s = mean_std([r["failures"][key] for r in runs])
        mean["failures"][key], std["failures"][key] = round(m, 3), round(s, 3)
    for key in _TOTALS:
        if not all(key in r for r in runs):
            continue  # pits_met: runs stored without it
        m, s = mean_std([r[key] for r in runs])
        mean[key], std[key] = round(m, 3), round(s, 3)
    return {"mean": mean, "std": std}


def percent(share: float | None) -> str:
    """A share as a whole percentage; "–" for none."""
    return "–" if share is None else f"{100 * share:.0f}%"
