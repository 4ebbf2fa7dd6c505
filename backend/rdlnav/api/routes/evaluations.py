"""Evaluations over HTTP: the stored results, their figures, Table I and the leaderboard."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import FileResponse

from rdlnav.evaluation import (
    EvalError,
    check_claim,
    list_evaluations,
    load_evaluation,
    pool_runs,
    public,
    table_one,
)
from rdlnav.evaluation.evaluate import FIGURE

__all__ = ["router"]

router = APIRouter(prefix="/api/evaluations")


def _dir(request: Request) -> Path:
    return request.app.state.models_dir / "evaluations"


def _rank(ev: dict[str, Any]) -> tuple[float, ...]:
    f = ev["mean"]["failures"]
    return (f["falling"], f["lost_trajectory"], f["too_near_wall"], -ev["mean"]["distance_m"])


@router.get("")
def evaluations(request: Request, world: str | None = None) -> list[dict[str, Any]]:
    """Every stored evaluation, newest first, without per-run paths."""
    return list_evaluations(_dir(request), world=world)


@router.get("/table")
def table(request: Request, world: str = "test", group: str | None = None) -> dict[str, Any]:
    """Table I for a world, the claim check, and the leaderboard of every evaluated model.

    With `group`, the columns pool the runs of that group's evaluations (a `rdlnav reproduce`
    run, or any label given at evaluation time); without it, each controller's column is its
    latest evaluation on the world.
    """
    evs = list_evaluations(_dir(request), world=world)
    if group is not None:
        chosen = [e for e in evs if e.get("group") == group]
    else:
        latest: dict[str, dict[str, Any]] = {}
        for e in evs:  # newest first
            latest.setdefault(e["controller"], e)
        chosen = list(latest.values())
    t = table_one(pool_runs(chosen))
    board = [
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
        for i, e in enumerate(sorted(evs, key=_rank))
    ]
    return {
        "world": world,
        "group": group,
        "groups": sorted({e["group"] for e in evs if e.get("group")}),
        "evaluations": [e["id"] for e in chosen],
        "table": t,
        "claim": check_claim(t),
        "leaderboard": board,
    }


@router.get("/{eval_id}")
def evaluation(eval_id: str, request: Request) -> dict[str, Any]:
    """One evaluation with its failure events (paths are in the figure)."""
    try:
        doc = load_evaluation(eval_id, _dir(request))
    except EvalError as e:
        raise HTTPException(404, str(e)) from None
    out = public(doc)
    out["events"] = [dict(ev, run=r["run"]) for r in doc["runs"] for ev in r.get("events", [])]
    return out


@router.get("/{eval_id}/figure.png")
def figure(eval_id: str, request: Request) -> FileResponse:
    try:
        doc = load_evaluation(eval_id, _dir(request))
    except EvalError as e:
        raise HTTPException(404, str(e)) from None
    path = Path(doc["path"]) / FIGURE
    if not path.is_file():
        raise HTTPException(404, f"evaluation {eval_id} has no figure")
    return FileResponse(path, media_type="image/png")
