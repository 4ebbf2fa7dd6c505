"""A DAgger job: `rdlnav dagger` in a worker process, reported round by round."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any

from rdlnav.learning.progress import StopCheck

__all__ = ["run_dagger_job"]

Report = Callable[[dict[str, Any]], None]
_CFG_KEYS = ("rounds", "frames_per_round", "mode", "seed", "episode_steps", "epochs", "val_steps")


def run_dagger_job(
    params: dict[str, Any],
    *,
    db_url: str,
    models_dir: Path,
    worlds_dir: Path,
    report: Report,
    should_stop: StopCheck,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run the loop the parameters describe; the job's metrics and its result (the rounds)."""
    from rdlnav.learning.dagger import DaggerCfg, chosen_round, run_dagger

    known = {f.name for f in fields(DaggerCfg)}
    given = {k: params[k] for k in _CFG_KEYS if k in known and params.get(k) is not None}
    world = params.get("world_path") or params.get("world") or "train"
    # The world files the server resolved, else the names.
    for key, paths in (("more_worlds", "more_world_paths"), ("val_worlds", "val_world_paths")):
        if worlds := params.get(paths) or params.get(key):
            given[key] = tuple(worlds)
    if params.get("val_starts"):
        given["val_starts"] = tuple(params["val_starts"])
    cfg = DaggerCfg(controller=params["controller"], world=world, run=params.get("run"), **given)

    def on_round(row: dict[str, Any]) -> None:
        report({"phase": "dagger", "round": row["round"], "rounds": cfg.rounds, "row": row})

    rows = run_dagger(
        cfg,
        db=db_url,
        models_dir=models_dir,
        worlds_dir=worlds_dir,
        base_model=params.get("base_model"),
        demos=params.get("demos") or "tag=demo",
        log=lambda line: report({"phase": "dagger", "log": line}),
        on_round=on_round,
        should_stop=should_stop,
    )
    # The loop's model is its best round on validation (chosen_round), not simply its last.
    chosen = rows[chosen_round(rows)]
    metrics = {
        "rounds": cfg.rounds,
        "frames_added": rows[-1]["frames_total_added"],
        "chosen_round": chosen["round"],
        "model_id": chosen["model_id"],
        "val": {k: chosen["val"][k] for k in ("falling", "too_near_wall", "lost_trajectory")},
    }
    result = {"model_id": chosen["model_id"], "chosen_round": chosen["round"], "rounds": rows}
    return metrics, result | {"config": cfg.as_dict()}
