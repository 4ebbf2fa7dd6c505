"""Evaluations over HTTP: the stored results, their figures, Table I and the leaderboard."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException
from fastapi.responses import FileResponse

from rdlnav.api.deps import ModelsDirDep, ReferenceDirDep
from rdlnav.evaluation import (
    EvalError,
    check_claim,
    list_evaluations,
    load_evaluation,
    pool_runs,
    public,
    table_one,
)
from rdlnav.evaluation.evaluate import figure_file
from rdlnav.evaluation.reference import (
    BadReference,
    NoReference,
    load_reference,
    reference_figure,
)
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.worlds import tables_by_world

__all__ = ["router"]

router = APIRouter(prefix="/api/evaluations")


def _dir(models_dir: Path) -> Path:
    return models_dir / "evaluations"


def _rank(ev: dict[str, Any]) -> tuple[float, ...]:
    f = ev["mean"]["failures"]
    return (f["falling"], f["lost_trajectory"], f["too_near_wall"], -ev["mean"]["distance_m"])


def _columns(evs: list[dict[str, Any]], group: str | None) -> list[dict[str, Any]]:
    """The evaluations Table I pools: a group's, or each controller's latest."""
    if group is not None:
        return [e for e in evs if e.get("group") == group]
    latest: dict[str, dict[str, Any]] = {}
    for e in evs:  # newest first
        latest.setdefault(e["controller"], e)
    return list(latest.values())


def _on_world(ev: dict[str, Any], world: str) -> dict[str, Any]:
    """An evaluation's summary on one world: its own, or its runs on that world's."""
    if not ev.get("worlds"):
        return ev
    return ev | summarize([r for r in ev["runs"] if r.get("world") == world])


def _leaderboard(evs: list[dict[str, Any]], world: str) -> list[dict[str, Any]]:
    """Every evaluation ranked by falls, lost trajectories, nearness to the wall, distance,
    on the world."""
    here = [_on_world(e, world) for e in evs]
    return [
        {
            "rank": i + 1,
            "id": e["id"],
            "model": e["model"],
            "controller": e["controller"],
            "group": e.get("group"),
            "runs": e["config"]["runs"],
            "steps": e["config"]["steps"],
            "mean": e["mean"],
            "std": e["std"],
            "created_at": e.get("created_at"),
        }
        for i, e in enumerate(sorted(here, key=_rank))
    ]


@router.get("")
def evaluations(models_dir: ModelsDirDep, world: str | None = None) -> list[dict[str, Any]]:
    """Every stored evaluation, newest first, without per-run paths."""
    return list_evaluations(_dir(models_dir), world=world)


@router.get("/table")
def table(
    models_dir: ModelsDirDep, world: str = "test", group: str | None = None
) -> dict[str, Any]:
    """Table I for a world, the claim check, the same evaluations on every world they cover
    and pooled, the figures, and the leaderboard of every evaluated model.

    With `group`, the columns pool the runs of that group's evaluations (a `rdlnav reproduce`
    run, or any label given at evaluation time); without it, each controller's column is its
    latest evaluation with runs on the world.
    """
    evs = list_evaluations(_dir(models_dir), world=world)
    chosen = _columns(evs, group)
    t = table_one(pool_runs(chosen, world=world))
    return {
        "world": world,
        "group": group,
        "groups": sorted({e["group"] for e in evs if e.get("group")}),
        "evaluations": [e["id"] for e in chosen],
        "figures": [_figure(e, world) for e in chosen],
        "table": t,
        "claim": check_claim(t),
        "per_world": tables_by_world(pool_runs(chosen), default_world=world),
        "leaderboard": _leaderboard(evs, world),
    }


@router.get("/reference")
def reference(reference_dir: ReferenceDirDep) -> dict[str, Any] | None:
    """The full reproduction that ships with the project: its Table I on the Test world, the
    claim, the DAgger rounds, the targets and the figures, with when and where it ran.

    null where the server shows none (not configured, or no results in its folder); a 500
    naming the fault where its results cannot be read.
    """
    if reference_dir is None:
        return None
    try:
        return load_reference(reference_dir)
    except NoReference:
        return None
    except BadReference as e:
        raise HTTPException(500, str(e)) from None


@router.get("/reference/figures/{name}.png")
def reference_figure_png(name: str, reference_dir: ReferenceDirDep) -> FileResponse:
    """One of the shipped reproduction's trajectory figures, by its controller's name."""
    if reference_dir is None:
        raise HTTPException(404, "this server shows no reference reproduction")
    try:
        path = reference_figure(reference_dir, name)
    except BadReference as e:
        raise HTTPException(404, str(e)) from None
    return FileResponse(path, media_type="image/png")


def _figure(ev: dict[str, Any], world: str) -> dict[str, str]:
    """Where the page finds an evaluation's figure on `world`."""
    url = f"/api/evaluations/{ev['id']}/figure.png"
    if ev.get("worlds"):
        url += f"?world={world}"
    return {"id": ev["id"], "world": world, "url": url}


@router.get("/{eval_id}")
def evaluation(eval_id: str, models_dir: ModelsDirDep) -> dict[str, Any]:
    """One evaluation with its failure events (paths are in the figure)."""
    try:
        doc = load_evaluation(eval_id, _dir(models_dir))
    except EvalError as e:
        raise HTTPException(404, str(e)) from None
    out = public(doc)
    out["events"] = [dict(ev, run=r["run"]) for r in doc["runs"] for ev in r.get("events", [])]
    return out


@router.get("/{eval_id}/figure.png")
def figure(eval_id: str, models_dir: ModelsDirDep, world: str | None = None) -> FileResponse:
    """The evaluation's trajectory figure on `world` (default: its first world)."""
    try:
        doc = load_evaluation(eval_id, _dir(models_dir))
        path = Path(doc["path"]) / figure_file(doc, world)
    except EvalError as e:
        raise HTTPException(404, str(e)) from None
    if not path.is_file():
        raise HTTPException(404, f"evaluation {eval_id} has no figure")
    return FileResponse(path, media_type="image/png")
