"""The report's sections beyond the Test world: each world and all pooled, and DAgger rounds."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rdlnav.evaluation.dagger_stage import CHOSEN
from rdlnav.evaluation.stats import percent
from rdlnav.evaluation.table import ROWS, UNITS, label
from rdlnav.evaluation.worlds import POOLED
from rdlnav.learning.dagger import OUT_OF_BAND_WEIGHT

__all__ = ["PAPER_ROWS", "dagger_section", "mean_cell", "round_label", "worlds_section"]

PAPER_ROWS = ("falling", "too_near_wall")  # the counters the paper reports


def mean_cell(mean: float, std: float, ci: Sequence[float] | None = None) -> str:
    """`mean ± std [lo, hi]`, without the interval where there is none."""
    text = f"{mean:.1f} ± {std:.1f}"
    return text if ci is None else text + f" [{ci[0]:.1f}, {ci[1]:.1f}]"


def _heading(world: str, test_world: str) -> str:
    if world == POOLED:
        return "all worlds pooled"
    return f"{world} (Test)" if world == test_world else world


def _counter_table(tables: Mapping[str, Any], key: str, test_world: str) -> list[str]:
    """One counter: controllers as rows, worlds (and pooled) as columns."""
    worlds = list(tables)
    kinds: list[str] = []
    for w in worlds:
        kinds += [c["key"] for c in tables[w]["table"]["columns"] if c["key"] not in kinds]
    head = f"| {ROWS[key]} ({UNITS[key]} per run) | "
    head += " | ".join(_heading(w, test_world) for w in worlds) + " |"
    lines = [head, "|---|" + "---|" * len(worlds)]
    for kind in kinds:
        cells = []
        for w in worlds:
            row = next(r for r in tables[w]["table"]["rows"] if r["key"] == key)
            c = row["cells"].get(kind)
            cells.append("–" if c is None else mean_cell(c["mean"], c["std"], c.get("ci")))
        lines.append(f"| {label(kind)} | " + " | ".join(cells) + " |")
    return lines


def _claims_table(tables: Mapping[str, Any], test_world: str) -> list[str]:
    """Each check of the claim on each world and pooled: holds or not, and its p."""
    worlds = [w for w in tables if tables[w]["claim"]["holds"] is not None]
    if not worlds:
        return []
    lines = [
        "| check | " + " | ".join(_heading(w, test_world) for w in worlds) + " |",
        "|---|" + "---|" * len(worlds),
    ]
    for i, check in enumerate(tables[worlds[0]]["claim"]["checks"]):
        cells = []
        for w in worlds:
            c = tables[w]["claim"]["checks"][i]
            p = "" if c.get("p_value") is None else f" (p = {c['p_value']:.3f})"
            cells.append(("yes" if c["holds"] else "NO") + p)
        lines.append(f"| {check['check']} | " + " | ".join(cells) + " |")
    return lines


def worlds_section(tables: Mapping[str, Any], *, test_world: str) -> list[str]:
    """## Per world: the paper's counters on every world and pooled, and the claim on each.

    `tables` is `tables_by_world`'s: {world: {"table", "claim"}, ..., "pooled": ...}.
    """
    lines = [
        "",
        "## Per world",
        "",
        "The same controllers on every world of the evaluation, and on all of them pooled "
        "(each seed's runs on every world averaged into one value per seed). Mean ± std over "
        "seeds [95% bootstrap interval].",
        "",
    ]
    for key in PAPER_ROWS:
        lines += _counter_table(tables, key, test_world) + [""]
    return lines + _claims_table(tables, test_world)


def _worlds_of(rounds: Sequence[Mapping[str, Any]]) -> list[str]:
    worlds: list[str] = []
    for r in rounds:
        worlds += [w for w in r["worlds"] if w not in worlds]
    return worlds


def _summary_cell(summary: Mapping[str, Any] | None, key: str) -> str:
    if summary is None:
        return "–"
    ci = summary.get("ci", {}).get("failures", {}).get(key)
    return mean_cell(summary["mean"]["failures"][key], summary["std"]["failures"][key], ci)


def _or_dash(value: float | None) -> str:
    """A count as a whole number (a mean over seeds rounded), "–" for none (the expert's)."""
    return "–" if value is None else f"{value:.0f}"


def round_label(row: Mapping[str, Any]) -> str:
    """A row's round: its number, or for the chosen row the round each seed's loop gave."""
    if row["round"] == CHOSEN:
        return "best on validation (" + ", ".join(str(r) for r in row.get("rounds", [])) + ")"
    return _or_dash(row["round"])


def _val_cell(row: Mapping[str, Any]) -> str:
    """The Train world's validation of a row's models: falls / too far, mean over seeds."""
    vals = row.get("val") or []
    if not vals:
        return "–"
    falls = sum(v["falling"] for v in vals) / len(vals)
    far = sum(v["too_far_wall"] for v in vals) / len(vals)
    return f"{falls:.1f} / {far:.0f}"


def dagger_section(rounds: Sequence[Mapping[str, Any]]) -> list[str]:
    """## Beyond the paper: DAgger rounds, their data and their failures on each world.

    Each round: {"controller", "round", "frames_added", "takeover_share", "val", "worlds":
    {world: summary}} with a summary as `summarize` gives it; round "chosen" is each seed's
    best round on the Train world's validation.
    """
    worlds = _worlds_of(rounds)
    val_steps = next((v.get("steps") for r in rounds for v in r.get("val") or []), None)
    run = f"a seed's run of {val_steps} steps" if val_steps else "a seed's run"
    head = "| controller | round | frames added | takeover share | "
    head += "Train validation: falls / too far | "
    head += " | ".join(f"{w}: {ROWS[k].lower()}" for w in worlds for k in PAPER_ROWS) + " |"
    lines = [
        "",
        "## Beyond the paper: DAgger",
        "",
        "A DAgger round adds frames of the controller's own driving, labelled by the expert, "
        "and trains again. Frames added: in that round (for \"best on validation\", in all "
        "the rounds up to the chosen one); takeover share: the share of the "
        "round's driven steps in which the expert took over; Train validation: the round's "
        f"models alone on the Train world (falls and steps too far, {run}, mean over "
        'seeds), which is what picks each seed\'s model. "best on validation" is, per seed, '
        "the round whose validation was best (falls + lost trajectories + "
        f"{OUT_OF_BAND_WEIGHT:g} x the share of "
        "steps outside the wall band); its runs are the loops' result. Test and generated "
        "worlds: mean ± std over seeds [95% bootstrap interval] per run.",
        "",
        head,
        "|---|---|---|---|---|" + "---|" * (len(worlds) * len(PAPER_ROWS)),
    ]
    for r in rounds:
        cells = [_summary_cell(r["worlds"].get(w), k) for w in worlds for k in PAPER_ROWS]
        lines.append(
            f"| {label(r['controller'])} | {round_label(r)} | {_or_dash(r['frames_added'])} "
            f"| {percent(r.get('takeover_share'))} | {_val_cell(r)} | " + " | ".join(cells) + " |"
        )
    return lines
