"""The statistics over seeds: intervals and p-values of small samples worked out by hand."""

from __future__ import annotations

import itertools
import math

import pytest

from rdlnav.evaluation import stats
from rdlnav.evaluation.stats import bootstrap_ci, cell, permutation_p, seed_values, summarize
from rdlnav.sim.failures import FAILURE_KEYS


def test_exact_bootstrap_intervals_of_small_samples() -> None:
    # [1, 3]: resample means 1, 2, 3 with chances 1/4, 1/2, 1/4.
    assert bootstrap_ci([1, 3]) == (1.0, 3.0)
    # [0, 0, 3]: means 0, 1, 2, 3 with chances 8/27, 12/27, 6/27, 1/27; the cumulative share
    # reaches 97.5% only at 3 (26/27 = 96.3% at 2).
    assert bootstrap_ci([0, 0, 3]) == (0.0, 3.0)
    # At 90% the upper point is the smallest mean reaching 95%: 2.
    assert bootstrap_ci([0, 0, 3], level=0.90) == (0.0, 2.0)
    # Five equal values: no spread, a point.
    assert bootstrap_ci([4, 4, 4, 4, 4]) == (4.0, 4.0)
    assert bootstrap_ci([7]) == (7.0, 7.0) and bootstrap_ci([]) == (0.0, 0.0)


def test_the_drawn_bootstrap_is_fixed_and_near_the_exact_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Enumerating the multisets with their weights equals the brute force over n^n resamples.
    six = [0, 3, 1, 7, 10, 2]
    assert bootstrap_ci(six) == pytest.approx(_by_brute_force(six))
    values = [0, 3, 1, 7, 10, 2, 5, 4, 8]  # 9 values: 24,310 resamples, more than enumerated
    assert math.comb(17, 9) > stats.EXACT_LIMIT
    drawn = bootstrap_ci(values)
    assert drawn == bootstrap_ci(values), "the same values give the same interval"
    monkeypatch.setattr(stats, "EXACT_LIMIT", 30_000)
    exact = bootstrap_ci(values)
    assert drawn == pytest.approx(exact, abs=0.15)


def _by_brute_force(values: list[float]) -> tuple[float, float]:
    """The exact percentile interval from every ordered resample (n^n of them)."""
    n = len(values)
    means = sorted(sum(c) / n for c in itertools.product(values, repeat=n))
    total = len(means)
    lo = means[math.ceil(0.025 * total - 1e-9) - 1]
    hi = means[math.ceil(0.975 * total - 1e-9) - 1]
    return lo, hi


def test_exact_permutation_p_values() -> None:
    # Fully separated groups of 3: only the 2 extreme splits of 20 are as far apart.
    assert permutation_p([1, 2, 3], [4, 5, 6]) == pytest.approx(2 / 20)
    # Groups of 5 seeds: the smallest p there can be, 2 of 252 splits.
    assert permutation_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]) == pytest.approx(2 / 252)
    # [0, 1] against [1, 2]: of the 6 splits, 4 give |difference| >= 1.
    assert permutation_p([0, 1], [1, 2]) == pytest.approx(4 / 6)
    # No difference at all: p = 1; an empty group: no test.
    assert permutation_p([0, 0, 0], [0, 0, 0]) == 1.0
    assert permutation_p([], [1.0]) is None
    # The order of the groups does not matter for a two-sided test.
    assert permutation_p([16, 15, 17, 17, 16], [0, 3, 1, 7, 10]) == pytest.approx(2 / 252)
    assert permutation_p([2.4, 1], [4.2, 3]) == permutation_p([4.2, 3], [2.4, 1])


def test_drawn_permutation_p_is_fixed_and_never_zero() -> None:
    a, b = list(range(12)), list(range(30, 42))  # C(24, 12) splits: drawn
    p = permutation_p(a, b)
    assert p == permutation_p(a, b) and p == pytest.approx(1 / (stats.SPLITS + 1))


def test_runs_of_one_seed_are_averaged_before_the_spread() -> None:
    def run(seed: int, falls: int) -> dict:
        return {"seed": seed, "failures": dict.fromkeys(FAILURE_KEYS, 0) | {"falling": falls}}

    runs = [run(0, 2), run(0, 4), run(1, 10), run(1, 12)]  # two start poses per seed
    falls = seed_values(runs, lambda r: r["failures"]["falling"])
    assert falls == [3.0, 11.0]
    c = cell(runs, lambda r: r["failures"]["falling"])
    assert c["mean"] == 7.0 and c["std"] == pytest.approx(5.657, abs=1e-3)
    assert c["n"] == 4 and c["seeds"] == 2 and c["ci"] == [3.0, 11.0]
    unseeded = [{k: v for k, v in r.items() if k != "seed"} for r in runs]
    assert seed_values(unseeded, lambda r: r["failures"]["falling"]) == [2, 4, 10, 12]
    summary = summarize([r | {"distance_m": 5.0} for r in runs])
    assert summary["seeds"] == 2 and summary["ci"]["failures"]["falling"] == [3.0, 11.0]
    assert summary["mean"]["distance_m"] == 5.0 and "pits_met" not in summary["mean"]
