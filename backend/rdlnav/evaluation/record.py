"""An evaluation's results document, typed: built once, written as results.json, read as JSON.

The stored file, the `--json` output, the jobs' results and the API all read the JSON that
`as_dict()` and `public()` give; its keys and their order are the file format.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from typing import Any

from rdlnav.evaluation.stats import summarize

__all__ = ["EvalConfig", "EvaluationRecord", "evaluation_record", "public"]


@dataclass(frozen=True, kw_only=True)
class EvalConfig:
    """What the runs were: how many per world, how long, the first seed, the output mode, and
    the start poses when they were chosen (else start pose seed + i for run i)."""

    runs: int
    steps: int
    seed: int
    mode: str | None = None
    starts: list[int] | None = None


@dataclass(frozen=True, kw_only=True)
class EvaluationRecord:
    """One controller's runs on one world or several, with their mean, spread and interval."""

    id: str
    model: str  # a model id, "expert", or "<kind> xN seeds" for a reproduction's pooled models
    controller: str  # the model's kind, or "expert"
    world: str  # the world's name; with several, their names joined by "+"
    group: str | None
    config: EvalConfig
    runs: list[dict[str, Any]]  # each run's result (run_one), paths and events included
    mean: dict[str, Any]
    std: dict[str, Any]
    ci: dict[str, Any]  # 95% bootstrap intervals of the means, over seeds
    seeds: int  # how many seeds the statistics are over
    created_at: str
    worlds: list[str] | None = None  # with several worlds, their names (each run has its own)
    models: list[str] | None = None  # a reproduction's: the model of each run
    wall_s: float | None = None  # how long the runs took
    path: str | None = None  # the folder it is stored in (not part of the file)

    def as_dict(self) -> dict[str, Any]:
        """The content of results.json."""
        doc: dict[str, Any] = {"id": self.id, "model": self.model}
        if self.models is not None:
            doc["models"] = self.models
        doc |= {"controller": self.controller, "world": self.world}
        if self.worlds is not None:
            doc["worlds"] = self.worlds
        doc |= {
            "group": self.group,
            "config": asdict(self.config),
            "runs": self.runs,
            "mean": self.mean,
            "std": self.std,
            "ci": self.ci,
            "seeds": self.seeds,
            "created_at": self.created_at,
        }
        if self.wall_s is not None:
            doc["wall_s"] = self.wall_s
        return doc

    def public(self) -> dict[str, Any]:
        """What `--json`, the jobs and the lists show: no per-run paths or events."""
        doc = self.as_dict()
        return public(doc | {"path": self.path} if self.path is not None else doc)


def evaluation_record(
    *,
    eval_id: str,
    model: str,
    controller: str,
    world: str,
    group: str | None,
    config: EvalConfig,
    runs: Sequence[dict[str, Any]],
    models: list[str] | None = None,
    worlds: list[str] | None = None,
    wall_s: float | None = None,
    path: str | None = None,
) -> EvaluationRecord:
    """The record of finished runs, summarised and stamped now."""
    return EvaluationRecord(
        id=eval_id,
        model=model,
        controller=controller,
        world=world,
        group=group,
        config=config,
        runs=list(runs),
        **summarize(runs),
        created_at=datetime.now(UTC).isoformat(timespec="seconds"),
        models=models,
        worlds=worlds,
        wall_s=wall_s,
        path=path,
    )


def public(doc: Mapping[str, Any]) -> dict[str, Any]:
    """An evaluation document without the per-run paths and events (what `--json` and lists
    show)."""
    runs = [{k: v for k, v in r.items() if k not in ("path", "events")} for r in doc["runs"]]
    return {k: v for k, v in doc.items() if k != "runs"} | {"runs": runs}
