"""Write the README's results block again from a reproduction's results.json.

The block between `<!-- results:start -->` and `<!-- results:end -->` in README.md is replaced
by Table I (the Test world's runs, with the paper's numbers), the DAgger rounds of the
reproduction's DAgger kinds on the Test world and the generated worlds pooled, and the targets
for RDL after DAgger, all computed from the document, so the README never states a number the
report does not.

    .venv/bin/python scripts/readme_results.py [docs/reproduction/results.json] [--readme README.md]
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rdlnav.evaluation.dagger_stage import CHOSEN, GENERATED
from rdlnav.evaluation.report import on_test_world
from rdlnav.evaluation.table import label, markdown_table
from rdlnav.evaluation.targets import dagger_targets, targets_section
from rdlnav.evaluation.worlds_report import mean_cell

START, END = "<!-- results:start -->", "<!-- results:end -->"
COUNTERS = {
    "falling": "falls",
    "too_near_wall": "too near (steps)",
    "too_far_wall": "too far (steps)",
}


def _cell(summary: Mapping[str, Any] | None, key: str) -> str:
    if summary is None:
        return "–"
    return mean_cell(summary["mean"]["failures"][key], summary["std"]["failures"][key])


def _dagger_table(doc: Mapping[str, Any]) -> list[str]:
    """Each DAgger kind's rounds: frames added, and falls, too near, too far per run on the
    Test world and on the generated worlds pooled."""
    test, generated = doc["config"]["test_world"], doc.get("generated_world_names", [])
    pooled = GENERATED if len(generated) > 1 else (generated or [GENERATED])[0]
    places = [(test, "Test"), (pooled, "generated worlds")]
    head = "| controller | round | frames added | "
    head += " | ".join(f"{name}: {c}" for _, name in places for c in COUNTERS.values()) + " |"
    lines = [head, "|---|---|---|" + "---|" * (len(places) * len(COUNTERS))]
    for row in doc["dagger"]:
        cells = [_cell(row["worlds"].get(w), k) for w, _ in places for k in COUNTERS]
        r = "–" if row["round"] is None else str(row["round"])
        if row["round"] == CHOSEN:
            r = "best on validation (" + ", ".join(str(x) for x in row["rounds"]) + ")"
        added = "–" if row["frames_added"] is None else f"{row['frames_added']:.0f}"
        lines.append(f"| {label(row['controller'])} | {r} | {added} | " + " | ".join(cells) + " |")
    return lines


def results_block(doc: Mapping[str, Any]) -> str:
    """The README's results block for a reproduction's results document."""
    here = on_test_world(doc, doc["config"]["test_world"])
    lines = [START, "", markdown_table(here["table"]), ""]
    if doc.get("dagger"):
        lines += [
            "Beyond the paper, DAgger from each seed's model (mean ± std over seeds; round 0 is "
            f"the Table I model; rounds 1 to {doc['config']['dagger_rounds']} drive the Test "
            "world from one start pose per seed; "
            '"best on validation" is each seed\'s round that drove best on the Train world, '
            "the loops' result, from both of Table I's poses; the generated worlds are "
            + ", ".join(f"`{w}`" for w in doc["config"]["generated_worlds"])
            + ", pooled):",
            "",
            *_dagger_table(doc),
            *targets_section(dagger_targets(doc)),
            "",
        ]
    t = doc["timings_s"]
    lines += [f"The whole reproduction took {t['total'] / 60:.0f} minutes here.", "", END]
    return "\n".join(lines)


def main() -> None:
    """Replace the README's results block."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", type=Path, nargs="?", default=Path("docs/reproduction/results.json"))
    p.add_argument("--readme", type=Path, default=Path("README.md"))
    args = p.parse_args()
    doc = json.loads(args.results.read_text())
    text = args.readme.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{args.readme} has no {START} ... {END} block")
    before, rest = text.split(START, 1)
    after = rest.split(END, 1)[1]
    args.readme.write_text(before + results_block(doc) + after)
    print(f"rewrote the results block of {args.readme} from {args.results}")


if __name__ == "__main__":
    main()
