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
from urllib.parse import quote

from rdlnav.evaluation.dagger_stage import GENERATED
from rdlnav.evaluation.table import label
from rdlnav.evaluation.worlds_report import PAPER_ROWS, round_label

__all__ = ["RESULTS", "BadReference", "NoReference", "load_reference", "reference_figure"]

RESULTS = "results.json"  # what `rdlnav reproduce --out DIR` writes into DIR
_NEEDED = ("table", "claim", "config", "created_at", "timings_s", "environment")


class BadReference(Exception):
    """There is no readable reference reproduction, or it lacks what the page shows."""


class NoReference(BadReference):
    """The folder holds no reproduction's results at all."""


def _read(directory: Path) -> dict[str, Any]:
    path = directory / RESULTS
    if not path.is_file():
        raise NoReference(f"no reference reproduction: {path} does not exist")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise BadReference(f"{path} is not a reproduction's results: {e}") from None
    if not isinstance(doc, dict):
        raise BadReference(f"{path} is not a reproduction's results: not a JSON object")
    missing = [key for key in _NEEDED if key not in doc]
    if missing:
        raise BadReference(f"{path} lacks {', '.join(missing)}: not a full reproduction")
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


def _test_world(doc: Mapping[str, Any]) -> str:
    """The Test world's name as its runs carry it (the name the page's world menu uses)."""
    for entry in doc.get("controllers", {}).values():
        for run in entry.get("runs", []):
            return run["world"]
    return doc["config"].get("test_world", "test")


def load_reference(directory: Path) -> dict[str, Any]:
    """What the evaluation page shows of the reproduction in `directory`.

    Raises NoReference when there is none there, BadReference when it is not a full
    reproduction's.
    """
    doc = _read(directory)
    try:
        return _page(doc)
    except (KeyError, TypeError, AttributeError, ValueError) as e:
        path = directory / RESULTS
        raise BadReference(f"{path} is not a full reproduction's results: {e!r}") from None


def _page(doc: Mapping[str, Any]) -> dict[str, Any]:
    env, test_world, targets = doc["environment"], _test_world(doc), doc.get("dagger_targets")
    if targets is not None:
        targets = {"label": label(targets["controller"])} | targets
    return {
        "world": test_world,
        "created_at": doc["created_at"],
        "minutes": round(doc["timings_s"]["total"] / 60),
        "machine": f"{env.get('cpu', 'unknown CPU')}, {env.get('cpu_count', '?')} cores",
        "table": doc["table"],
        "claim": doc["claim"],
        "beyond": _beyond(doc.get("dagger") or [], test_world),
        "targets": targets,
        "figures": [
            {"id": name, "url": f"/api/evaluations/reference/figures/{quote(name, safe='')}.png"}
            for name in doc.get("figures", {})
        ],
    }


def reference_figure(directory: Path, name: str) -> Path:
    """The file of the reference's figure `name` (a key of its results' figures)."""
    figures = _read(directory).get("figures", {})
    if not isinstance(figures, dict) or not isinstance(figures.get(name), str):
        raise BadReference(f"the reference reproduction has no figure {name!r}")
    path = (directory / figures[name]).resolve()
    if not path.is_relative_to(directory.resolve()) or not path.is_file():
        raise BadReference(f"the reference reproduction's figure {name!r} is missing")
    return path
