"""The paper's Table I: controllers as columns, failures as rows, mean, spread and interval
over seeds; the check of the paper's claim with a permutation test beside each comparison."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from rdlnav.evaluation.stats import cell, permutation_p
from rdlnav.learning.kinds import ABLATIONS, END_TO_END, KINDS, LINEAR, METHOD, PAPER_KINDS

__all__ = [
    "EXPERT",
    "PAPER",
    "PAPER_STEPS",
    "RIVALS",
    "ROWS",
    "UNITS",
    "check_claim",
    "label",
    "markdown_table",
    "pool_runs",
    "row_label",
    "steps_caveat",
    "table_one",
]

EXPERT = "expert"  # the scripted driver, evaluated beside the learned controllers
RIVALS = tuple(k for k in PAPER_KINDS if k != METHOD)  # what the claim compares RDL with

ROWS = {  # every key of rdlnav.sim.failures.FAILURE_KEYS, the paper's two first
    "falling": "Falling and losing balance",
    "too_near_wall": "Too near to wall",
    "lost_trajectory": "Lost trajectory",
    "no_visible_trajectory": "No visible trajectory",
    "too_far_wall": "Too far from wall",
}
# What a row counts: a fall or a lost trajectory puts the robot back on the route, so each
# counts once per event; the other flags count every control step in which they hold.
UNITS = {
    "falling": "events",
    "too_near_wall": "steps",
    "lost_trajectory": "events",
    "no_visible_trajectory": "steps",
    "too_far_wall": "steps",
}
assert set(UNITS) == set(ROWS), "every row says what it counts"
PAPER_STEPS = 1800  # the paper's runs: about 1,800 control steps each on its Test world
# Table I of the paper: mean failures per run on its Test world.
PAPER: dict[str, dict[str, float]] = {
    LINEAR: {"falling": 13.0, "too_near_wall": 13.0},
    METHOD: {"falling": 1.6, "too_near_wall": 10.6},
    END_TO_END: {"falling": 15.4, "too_near_wall": 73.2},
}
assert tuple(PAPER) == PAPER_KINDS, "the paper's Table I has a column for each paper kind"


def label(kind: str) -> str:
    """A controller's name in tables and figures (the key itself if it is none we know)."""
    if kind in KINDS:
        return KINDS[kind].label
    return "Expert" if kind == EXPERT else kind


def row_label(key: str) -> str:
    """A failure row's name with what it counts: "Too near to wall (steps)"."""
    return f"{ROWS[key]} ({UNITS[key]})"


def pool_runs(
    evaluations: Iterable[Mapping[str, Any]], *, world: str | None = None
) -> dict[str, list[dict[str, Any]]]:
    """Every run of the given evaluations (with `world`, only its runs on that world), grouped
    by controller kind, each naming its world (a run stored without one ran on its
    evaluation's world)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for ev in evaluations:
        runs = [r if "world" in r else r | {"world": ev["world"]} for r in ev["runs"]]
        runs = [r for r in runs if world is None or r["world"] == world]
        if runs:
            out.setdefault(ev["controller"], []).extend(runs)
    return out


def table_one(runs_by_controller: Mapping[str, Sequence[Mapping[str, Any]]]) -> dict[str, Any]:
    """Mean, sample standard deviation and 95% interval over seeds of each failure per run,
    with the paper's values (see rdlnav.evaluation.stats for the method)."""
    order = [c for c in (*PAPER_KINDS, *ABLATIONS, EXPERT) if c in runs_by_controller]
    order += sorted(set(runs_by_controller) - set(order))
    rows = []
    for key in ROWS:  # the paper's two rows first, then ours
        cells = {}
        for c in order:
            stats = cell(runs_by_controller[c], lambda r, k=key: r["failures"][k])
            stats["paper"] = PAPER.get(c, {}).get(key)
            cells[c] = stats
        rows.append({"key": key, "label": row_label(key), "unit": UNITS[key], "cells": cells})
    table = {
        "columns": [{"key": c, "label": label(c)} for c in order],
        "rows": rows,
        "runs": {c: len(runs_by_controller[c]) for c in order},
        "seeds": {c: rows[0]["cells"][c]["seeds"] for c in order},
        "steps": {c: _lengths(runs_by_controller[c]) for c in order},
    }
    return table | {"paper_steps": PAPER_STEPS, "caveat": steps_caveat(table)}


def _lengths(runs: Sequence[Mapping[str, Any]]) -> list[int]:
    """The distinct steps per run of these runs (none for runs that do not say)."""
    return sorted({r["steps"] for r in runs if "steps" in r})


def steps_caveat(table: Mapping[str, Any]) -> str | None:
    """A warning when a column's runs are not the paper's length; None when all are.

    Counts per run grow with the run's length, and not in proportion (falls and lost
    trajectories restart the robot, pits lie where they lie), so the counts are not scaled.
    """
    steps = table.get("steps") or {}
    other = {
        c["label"]: steps[c["key"]]
        for c in table["columns"]
        if steps.get(c["key"]) and steps[c["key"]] != [PAPER_STEPS]
    }
    if not other:
        return None
    lengths = ", ".join(f"{name} {' and '.join(map(str, s))}" for name, s in other.items())
    return (
        f"Steps per run: {lengths}; the paper's runs are {PAPER_STEPS:,} steps. Counts per run "
        "grow with a run's length, so these are not comparable with the paper's numbers: "
        f"evaluate with {PAPER_STEPS} steps per run to compare."
    )


def _p(o: Mapping[str, Any], rdl: Mapping[str, Any]) -> float | None:
    """The permutation test's p of RDL against another controller, from the cells' seeds."""
    if "seed_means" not in o or "seed_means" not in rdl:
        return None  # a table stored before cells kept their seeds' values
    p = permutation_p(o["seed_means"], rdl["seed_means"])
    return None if p is None else round(p, 4)


def _test(p: float | None, o: Mapping[str, Any], rdl: Mapping[str, Any]) -> str:
    """The p-value as the claim's detail says it."""
    if p is None:
        return ""
    return f"; permutation test p = {p:.3f} over {o['seeds']} and {rdl['seeds']} seeds"


def _falls_check(other: str, o_f: Mapping[str, Any], rdl_f: Mapping[str, Any]) -> dict[str, Any]:
    margin = o_f["mean"] - rdl_f["mean"]
    spread = o_f["std"] + rdl_f["std"]
    p = _p(o_f, rdl_f)
    return {
        "check": f"RDL falls less than {label(other)} beyond the spread",
        "holds": margin > spread,
        "detail": f"{label(other)} {o_f['mean']:.1f}+-{o_f['std']:.1f} vs RDL "
        f"{rdl_f['mean']:.1f}+-{rdl_f['std']:.1f}: margin {margin:.1f}, "
        f"spread {spread:.1f}" + _test(p, o_f, rdl_f),
        "p_value": p,
    }


def _near_check(other: str, o_n: Mapping[str, Any], rdl_n: Mapping[str, Any]) -> dict[str, Any]:
    p = _p(o_n, rdl_n)
    return {
        "check": f"RDL not worse than {label(other)} on too near to wall",
        "holds": rdl_n["mean"] - o_n["mean"] <= o_n["std"],
        "detail": f"{label(other)} {o_n['mean']:.1f}+-{o_n['std']:.1f} vs RDL "
        f"{rdl_n['mean']:.1f}+-{rdl_n['std']:.1f}" + _test(p, o_n, rdl_n),
        "p_value": p,
    }


def check_claim(table: Mapping[str, Any]) -> dict[str, Any]:
    """Does RDL fall less than SDL and MLP-LSTM beyond the spread, and not near the wall more?

    "Beyond the spread" means the mean +- one standard deviation intervals over seeds do not
    overlap: mean(other) - mean(RDL) > std(other) + std(RDL). "Not worse near the wall" means
    RDL's mean too-near count is within the other controller's own seed-to-seed spread above its
    mean: mean(RDL) <= mean(other) + std(other). RDL's own spread never excuses it. Beside each
    check, `p_value`: the two-sided permutation test of the two means over the seeds (how often
    splitting the seeds at random gives a difference as large); it does not decide `holds`.
    """
    cells = {r["key"]: r["cells"] for r in table["rows"]}
    if not all(c in cells["falling"] for c in PAPER_KINDS):
        return {"holds": None, "checks": [], "why": "needs evaluations of " + _names(PAPER_KINDS)}
    falls, near = cells["falling"], cells["too_near_wall"]
    checks = []
    for other in RIVALS:
        checks.append(_falls_check(other, falls[other], falls[METHOD]))
        checks.append(_near_check(other, near[other], near[METHOD]))
    return {"holds": all(c["holds"] for c in checks), "checks": checks}


def _names(kinds: Sequence[str]) -> str:
    """`a, b and c`."""
    return ", ".join(kinds[:-1]) + " and " + kinds[-1] if len(kinds) > 1 else "".join(kinds)


def _fmt(stats: Mapping[str, Any]) -> str:
    """`mean ± std [lo, hi]`, the interval where the cell has one."""
    text = f"{stats['mean']:.1f} ± {stats['std']:.1f}"
    if "ci" in stats:
        text += f" [{stats['ci'][0]:.1f}, {stats['ci'][1]:.1f}]"
    return text


def markdown_table(table: Mapping[str, Any]) -> str:
    """Our Table I beside the paper's, as Markdown."""
    cols = table["columns"]
    head = "| failure (mean ± std [95% CI] per run) | " + " | ".join(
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
            stats = row["cells"][c["key"]]
            cells.append(_fmt(stats))
            if c["key"] in PAPER:
                cells.append("—" if stats["paper"] is None else f"{stats['paper']:g}")
        name = row_label(row["key"]) if row["key"] in ROWS else row["label"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", _counts(table)]
    caveat = steps_caveat(table)
    if caveat:
        lines += ["", f"**Caveat.** {caveat}"]
    elif any((table.get("steps") or {}).values()):
        lines += ["", f"Steps per run: {PAPER_STEPS}, as in the paper."]
    return "\n".join(lines)


def _counts(table: Mapping[str, Any]) -> str:
    """How many runs (and, where fewer, seeds) each column rests on, and what [lo, hi] is."""
    cols, seeds = table["columns"], table.get("seeds") or {}
    runs = ", ".join(f"{c['label']} {table['runs'][c['key']]}" for c in cols)
    text = f"Runs per controller: {runs}."
    n = table["runs"]
    pooled = [c for c in cols if seeds.get(c["key"], n[c["key"]]) < n[c["key"]]]
    if pooled:
        text += " Seeds: " + ", ".join(f"{c['label']} {seeds[c['key']]}" for c in pooled) + "."
    if seeds:
        text += (
            " Mean and std are over seeds (each seed's runs averaged first); [lo, hi] is the "
            "95% bootstrap interval of the mean over seeds."
        )
    return text
