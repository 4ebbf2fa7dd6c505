"""Evaluations over several worlds: each run's world, the runs split by world, and pooled.

A run names the world it ran on (`run["world"]`, the world's name); a run stored before runs
did so ran on its evaluation's one world, which callers pass as `default_world`. Pooled means
every run of every world together, each seed's runs averaged first (rdlnav.evaluation.stats).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import check_claim, table_one

__all__ = ["POOLED", "split_by_world", "summarize_by_world", "tables_by_world", "world_of"]

POOLED = "pooled"  # the key of all worlds together, beside each world's name

Run = Mapping[str, Any]
RunsByKind = Mapping[str, Sequence[Run]]


def world_of(run: Run, default_world: str) -> str:
    """The name of the world a run ran on."""
    world = run.get("world") or default_world
    if world == POOLED:
        raise ValueError(f"a world may not be named {POOLED!r}: that name is all worlds pooled")
    return world


def split_by_world(
    runs_by_controller: RunsByKind, *, default_world: str
) -> dict[str, dict[str, list[Run]]]:
    """{world: {controller: its runs on that world}}, worlds in the order they first appear."""
    out: dict[str, dict[str, list[Run]]] = {}
    for kind, runs in runs_by_controller.items():
        for run in runs:
            out.setdefault(world_of(run, default_world), {}).setdefault(kind, []).append(run)
    return out


def summarize_by_world(runs: Sequence[Run], *, default_world: str) -> dict[str, Any]:
    """{world: summary of its runs, ..., "pooled": summary of all}; a summary is `summarize`'s."""
    worlds: dict[str, list[Run]] = {}
    for run in runs:
        worlds.setdefault(world_of(run, default_world), []).append(run)
    return {w: summarize(r) for w, r in worlds.items()} | {POOLED: summarize(runs)}


def tables_by_world(runs_by_controller: RunsByKind, *, default_world: str) -> dict[str, Any]:
    """{world: {"table": Table I of its runs, "claim": its claim check}, ..., "pooled": ...}."""
    out: dict[str, Any] = {}
    for world, runs in split_by_world(runs_by_controller, default_world=default_world).items():
        table = table_one(runs)
        out[world] = {"table": table, "claim": check_claim(table)}
    pooled = table_one({k: list(v) for k, v in runs_by_controller.items() if v})
    return out | {POOLED: {"table": pooled, "claim": check_claim(pooled)}}
