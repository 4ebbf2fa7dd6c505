"""What RDL after DAgger is asked to reach, checked on a reproduction's results.

The targets, for the paper's method after DAgger (each seed's loop gives the round whose model
validated best on the Train world), each a mean over its seeds' per-seed values (a seed's runs
averaged first, as everywhere in the statistics):
- on the Test world: at most 1.0 falls a run, no step too near the wall, at most 0.2 lost
  trajectories a run, fewer steps too far from the wall than twice the expert's, and the seeds'
  falls within a range of 3;
- on the generated worlds pooled: at most 1.5 falls a run;
- the loop's budget: at most 3 rounds and at most half the demonstrations' frames added.
Each check says whether it holds and the numbers behind it; none is relaxed to hold.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rdlnav.evaluation.dagger_stage import CHOSEN
from rdlnav.evaluation.stats import seed_values
from rdlnav.evaluation.table import EXPERT, label
from rdlnav.learning.kinds import METHOD

__all__ = ["dagger_targets", "targets_section"]

MAX_ROUNDS = 3
MAX_EXTRA_SHARE = 0.5  # of the demonstrations' frames
FALLS_TEST = 1.0
LOST_TEST = 0.2
FAR_FACTOR = 2.0  # too far: under this many times the expert's
FALLS_RANGE = 3.0
FALLS_GENERATED = 1.5

Run = Mapping[str, Any]


def _values(runs: Sequence[Run], key: str) -> list[float]:
    return seed_values(runs, lambda r: r["failures"][key])


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values) if values else float("nan")


def _rounds(n: int) -> str:
    return f"{n} round" + "s" * (n != 1)


def _check(name: str, holds: bool, detail: str) -> dict[str, Any]:
    return {"check": name, "holds": bool(holds), "detail": detail}


def _test_checks(test: Sequence[Run], expert: Sequence[Run]) -> list[dict[str, Any]]:
    falls, near = _values(test, "falling"), _values(test, "too_near_wall")
    lost, far = _values(test, "lost_trajectory"), _values(test, "too_far_wall")
    ref = _mean(_values(expert, "too_far_wall"))
    spread = max(falls) - min(falls)
    per_seed = ", ".join(f"{v:g}" for v in falls)
    return [
        _check(
            f"Test: falls at most {FALLS_TEST:g} a run",
            _mean(falls) <= FALLS_TEST,
            f"{_mean(falls):.2f} a run (seeds: {per_seed})",
        ),
        _check(
            "Test: no step too near the wall", _mean(near) == 0, f"{_mean(near):.2f} steps a run"
        ),
        _check(
            f"Test: lost trajectory at most {LOST_TEST:g} a run",
            _mean(lost) <= LOST_TEST,
            f"{_mean(lost):.2f} a run",
        ),
        _check(
            f"Test: too far from the wall under {FAR_FACTOR:g}x the expert's",
            _mean(far) < FAR_FACTOR * ref,
            f"{_mean(far):.0f} steps a run against the expert's {ref:.0f}",
        ),
        _check(
            f"Test: the seeds' falls within a range of {FALLS_RANGE:g}",
            spread <= FALLS_RANGE,
            f"range {spread:g} ({per_seed})",
        ),
    ]


def dagger_targets(doc: Mapping[str, Any]) -> dict[str, Any] | None:
    """The checks for the method after DAgger (its loops' chosen rounds); None without its
    loops."""
    loops = [lp for lp in doc.get("dagger_loops", []) if lp["controller"] == METHOD]
    if not loops:
        return None
    last = loops[0]["rounds"][-1]["round"]
    runs = doc["dagger_runs"].get(f"{METHOD}@{CHOSEN}", [])
    test_world = doc["config"]["test_world"]
    generated = set(doc.get("generated_world_names", ()))
    test = [r for r in runs if r["world"] == test_world]
    gen = [r for r in runs if r["world"] in generated]
    expert = doc["controllers"].get(EXPERT, {}).get("runs", [])
    checks = _test_checks(test, expert) if test and expert else []
    if gen:
        g = _mean(_values(gen, "falling"))
        name = f"generated worlds pooled: falls at most {FALLS_GENERATED:g} a run"
        checks.append(_check(name, g <= FALLS_GENERATED, f"{g:.2f} a run over {len(gen)} runs"))
    added = max(lp["rounds"][lp["chosen"]]["frames_total_added"] for lp in loops)
    budget = MAX_EXTRA_SHARE * doc["data"]["demo_frames"]
    checks.append(
        _check(
            f"budget: at most {MAX_ROUNDS} rounds, at most {budget:.0f} frames added",
            last <= MAX_ROUNDS and added <= budget,
            f"{_rounds(last)}, at most {added} frames added by a seed's loop",
        )
    )
    holds = all(c["holds"] for c in checks)
    chosen = [lp["chosen"] for lp in loops]
    return {"controller": METHOD, "round": last, "chosen": chosen, "checks": checks, "holds": holds}


def _chosen_line(targets: Mapping[str, Any]) -> list[str]:
    """Which round each seed's loop gave (its best on the Train world's validation)."""
    chosen = targets.get("chosen")
    if not chosen:
        return []
    rounds = ", ".join(str(r) for r in chosen)
    return [
        f"Each seed's model is its loop's round that validated best on the Train world "
        f"(rounds {rounds} for seeds in order); the Test and generated worlds only measure it.",
        "",
    ]


def targets_section(targets: Mapping[str, Any] | None) -> list[str]:
    """Markdown lines: each target, whether it holds, and its numbers."""
    if targets is None:
        return []
    lines = [
        "",
        f"### {label(targets['controller'])} after DAgger ({_rounds(targets['round'])}): "
        "the targets",
        "",
        *_chosen_line(targets),
        "| target | holds | measured |",
        "|---|---|---|",
    ]
    for c in targets["checks"]:
        lines.append(f"| {c['check']} | {'yes' if c['holds'] else 'NO'} | {c['detail']} |")
    return lines
