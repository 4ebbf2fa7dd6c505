"""The statistics of an evaluation: mean, spread, confidence interval and tests, over seeds.

The unit is the seed: in a reproduction each seed is one trained model, and its runs (several
start poses, several worlds) are averaged into one per-seed value first, because runs of the
same model are not independent of each other. A run without a seed counts as a seed of its
own; in a one-model evaluation every run has its own seed, so there the unit is the run.

- mean and std: the mean and the sample standard deviation (n - 1) of the per-seed values.
- ci: a 95% percentile bootstrap interval of that mean. Resample the n per-seed values with
  replacement, take each resample's mean, and keep the 2.5% and 97.5% points of those means
  (the smallest mean whose cumulative share reaches each point). For up to 8 seeds every
  distinct resample is enumerated with its multinomial weight, so the interval is exact and
  needs no random numbers; for more, 10,000 resamples drawn with a fixed seed.
- p: a two-sided exact permutation test of the difference of two means of per-seed values.
  Every way of splitting the pooled values into groups of the two sizes is enumerated; p is the
  share of splits whose absolute difference of means is at least the observed one. Beyond
  20,000 splits, 20,000 random splits drawn with a fixed seed, p = (hits + 1) / (draws + 1).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import Any

import numpy as np

from rdlnav.sim.failures import FAILURE_KEYS

__all__ = [
    "CONFIDENCE",
    "bootstrap_ci",
    "cell",
    "mean_std",
    "percent",
    "permutation_p",
    "seed_values",
    "summarize",
]

CONFIDENCE = 0.95
EXACT_LIMIT = 20_000  # enumerate the resamples or splits up to this many, else draw
DRAWS = 10_000  # bootstrap resamples drawn when there are too many to enumerate
SPLITS = 20_000  # permutation splits drawn when there are too many to enumerate
RNG_SEED = 0  # the draws' seed: the same values always give the same interval and p
_TIE = 1e-9  # two differences of means closer than this are equal (float noise)
_TOTALS = ("distance_m", "steps", "pits_met")  # per-run numbers summarised beside the failures

Run = Mapping[str, Any]


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (n - 1): the spread a claim is judged by."""
    n = len(values)
    if n == 0:
        return 0.0, 0.0
    mean = sum(values) / n
    var = sum((v - mean) ** 2 for v in values) / (n - 1) if n > 1 else 0.0
    return mean, math.sqrt(var)


def seed_values(runs: Sequence[Run], value: Callable[[Run], float]) -> list[float]:
    """The mean of `value` over each seed's runs, seeds in the order they first appear."""
    groups: dict[Hashable, list[float]] = {}
    for i, run in enumerate(runs):
        key = ("seed", run["seed"]) if run.get("seed") is not None else ("run", i)
        groups.setdefault(key, []).append(float(value(run)))
    return [sum(v) / len(v) for v in groups.values()]


def _quantile(means: np.ndarray, weights: np.ndarray, q: float) -> float:
    """The smallest mean whose cumulative weight reaches q."""
    order = np.argsort(means, kind="stable")
    cum = np.cumsum(weights[order])
    return float(means[order][np.searchsorted(cum, q - _TIE)])


@functools.cache
def _resamples(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every distinct bootstrap resample of n values (as index multisets) and its probability."""
    combos = np.array(list(itertools.combinations_with_replacement(range(n), n)))
    counts = np.stack([(combos == i).sum(axis=1) for i in range(n)], axis=1)
    ways = np.array([math.factorial(n) / math.prod(map(math.factorial, c)) for c in counts])
    return combos, ways / n**n


def bootstrap_ci(values: Sequence[float], level: float = CONFIDENCE) -> tuple[float, float]:
    """The percentile bootstrap interval of the mean of `values` (exact for up to 8 values)."""
    v = np.asarray(values, dtype=float)
    n = len(v)
    if n == 0:
        return 0.0, 0.0
    if math.comb(2 * n - 1, n) <= EXACT_LIMIT:
        combos, weights = _resamples(n)
    else:
        combos = np.random.default_rng(RNG_SEED).integers(0, n, size=(DRAWS, n))
        weights = np.full(DRAWS, 1 / DRAWS)
    means = v[combos].mean(axis=1)
    tail = (1 - level) / 2
    return _quantile(means, weights, tail), _quantile(means, weights, 1 - tail)


def _splits(n: int, k: int) -> np.ndarray:
    """Which of n pooled values go to the first group, one row per split of sizes k, n - k."""
    if math.comb(n, k) <= EXACT_LIMIT:
        rows = itertools.combinations(range(n), k)
        return np.array([np.isin(np.arange(n), r) for r in rows])
    rng = np.random.default_rng(RNG_SEED)
    return rng.permuted(np.tile(np.arange(n), (SPLITS, 1)), axis=1) < k


def permutation_p(a: Sequence[float], b: Sequence[float]) -> float | None:
    """Two-sided permutation p-value of mean(a) - mean(b); None when a group is empty."""
    if not a or not b:
        return None
    pooled = np.asarray([*a, *b], dtype=float)
    n, k = len(pooled), len(a)
    observed = abs(float(np.mean(a)) - float(np.mean(b)))
    first = _splits(n, k)
    diffs = (first @ pooled) / k - (~first @ pooled) / (n - k)
    hits = int(np.sum(np.abs(diffs) >= observed - _TIE))
    if math.comb(n, k) <= EXACT_LIMIT:
        return hits / len(first)
    return (hits + 1) / (len(first) + 1)


def cell(runs: Sequence[Run], value: Callable[[Run], float]) -> dict[str, Any]:
    """One cell of Table I: mean, spread and interval over seeds, the runs and seeds behind it
    and the per-seed values (which the tests of the claim compare)."""
    per_seed = seed_values(runs, value)
    mean, std = mean_std(per_seed)
    lo, hi = bootstrap_ci(per_seed)
    return {
        "mean": round(mean, 3),
        "std": round(std, 3),
        "n": len(runs),
        "ci": [round(lo, 3), round(hi, 3)],
        "seeds": len(per_seed),
        "seed_means": [round(v, 6) for v in per_seed],
    }


def _fields(runs: Sequence[Run]) -> dict[str, Callable[[Run], float]]:
    """What a summary covers: each failure count, and each total that every run has."""
    out: dict[str, Callable[[Run], float]] = {}
    for key in FAILURE_KEYS:
        out[f"failures.{key}"] = lambda r, k=key: r["failures"][k]
    for key in _TOTALS:
        if all(key in r for r in runs):  # pits_met: runs stored without it
            out[key] = lambda r, k=key: r[k]
    return out


def summarize(runs: Sequence[Run]) -> dict[str, Any]:
    """Mean, sample standard deviation and 95% interval over seeds of each failure count, the
    distance, the steps and (where every run has it) the pits met; and how many seeds."""
    out: dict[str, Any] = {part: {"failures": {}} for part in ("mean", "std", "ci")}
    for name, value in _fields(runs).items():
        c = cell(runs, value)
        for part in ("mean", "std", "ci"):
            where = out[part]["failures"] if name.startswith("failures.") else out[part]
            where[name.removeprefix("failures.")] = c[part]
    return out | {"seeds": len(seed_values(runs, lambda _r: 0.0))}


def percent(share: float | None) -> str:
    """A share as a whole percentage; "–" for none."""
    return "–" if share is None else f"{100 * share:.0f}%"
