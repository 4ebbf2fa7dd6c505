"""The reproduction that ships with rdlnav, as the evaluation page shows it.

A fresh install has evaluated nothing, so its Table I would be empty. The project ships the
results of one full `rdlnav reproduce` (docs/reproduction/results.json and its figures); this
module reads that file and gives the page what it needs: Table I on the Test world, the paper's
claim checked on it, the DAgger rounds beyond the paper on every world, the targets of RDL
after DAgger, the figures, and where and when the numbers were made. The page labels them as
the shipped reference, not this machine's numbers.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rdlnav.evaluation.dagger_stage import GENERATED
from rdlnav.evaluation.table import label
from rdlnav.evaluation.worlds_report import PAPER_ROWS, round_label

__all__ = ["RESULTS", "NoReference", "ReferenceError", "load_reference", "reference_figure"]

RESULTS = "results.json"  # what `rdlnav reproduce --out DIR` writes into DIR
_NEEDED = ("table", "claim", "config", "created_at", "timings_s", "environment")


class ReferenceError(Exception):
    """There is no readable reference reproduction, or it lacks what the page shows."""


class NoReference(ReferenceError):
    """The folder holds no reproduction's results at all."""


def _read(directory: Path) -> dict[str, Any]:
    path = directory / RESULTS
    if not path.is_file():
        raise NoReference(f"no reference reproduction: {path} does not exist")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ReferenceError(f"{path} is not a reproduction's results: {e}") from None
    if not isinstance(doc, dict):
        raise ReferenceError(f"{path} is not a reproduction's results: not a JSON object")
    missing = [key for key in _NEEDED if key not in doc]
    if missing:
        raise ReferenceError(f"{path} lacks {', '.join(missing)}: not a full reproduction")
    return doc


def _counters(summary: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The paper's counters of a world's summary as Table I cells: mean, std, interval."""
    if summary is None:
        return None
    ci = summary.get("ci", {}).get("failures", {})
    return {
        key: {
            "mean": summary["mean"]["failures"][key],
            "std": summary["std"]["failures"][key],
            "ci": ci.get(key),
        }
        for key in PAPER_ROWS
    }


def _beyond(rounds: Sequence[Mapping[str, Any]], test_world: str) -> dict[str, Any]:
    """The DAgger rows on the Test world and the generated worlds pooled, as the report's."""
    worlds = [w for w in (test_world, GENERATED) if any(w in r["worlds"] for r in rounds)]
    rows = [
        {
            "controller": r["controller"],
            "label": label(r["controller"]),
            "round": round_label(r),
            "frames_added": r.get("frames_added"),
            "worlds": {w: _counters(r["worlds"].get(w)) for w in worlds},
        }
        for r in rounds
    ]
    return {"worlds": worlds, "rows": rows}


def load_reference(directory: Path) -> dict[str, Any]:
    """What the evaluation page shows of the reproduction in `directory`.

    Raises NoReference when there is none there, ReferenceError when it is not a full
    reproduction's.
    """
    doc = _read(directory)
    env, test_world = doc["environment"], doc["config"].get("test_world", "test")
    targets = doc.get("dagger_targets")
    return {
        "world": test_world,
        "created_at": doc["created_at"],
        "minutes": round(doc["timings_s"]["total"] / 60),
        "machine": f"{env.get('cpu', 'unknown CPU')}, {env.get('cpu_count', '?')} cores",
        "table": doc["table"],
        "claim": doc["claim"],
        "beyond": _beyond(doc.get("dagger") or [], test_world),
        "targets": None if targets is None else {"label": label(targets["controller"])} | targets,
        "figures": [
            {"id": name, "url": f"/api/evaluations/reference/figures/{name}.png"}
            for name in doc.get("figures", {})
        ],
    }


def reference_figure(directory: Path, name: str) -> Path:
    """The file of the reference's figure `name` (a key of its results' figures)."""
    figures = _read(directory).get("figures", {})
    if name not in figures:
        raise ReferenceError(f"the reference reproduction has no figure {name!r}")
    path = (directory / figures[name]).resolve()
    if not path.is_relative_to(directory.resolve()) or not path.is_file():
        raise ReferenceError(f"the reference reproduction's figure {name!r} is missing")
    return path
