"""One evaluation: a controller, a world, N runs; its results file, its figure, the store of all.

An evaluation lives in a folder of its own (by default `models/evaluations/<id>/`) holding
`results.json` and `trajectories.png`. Its id names what it depends on
(`<model>-<world>-s<seed>-<runs>x<steps>`), so evaluating the same model again with the same seed
rewrites the same folder with the same numbers. The leaderboard and the Table I view read these
folders; nothing else is needed to rebuild them.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import Any

from rdlnav.evaluation.executors import OnDone, run_many
from rdlnav.evaluation.figure import draw_trajectories
from rdlnav.evaluation.record import EvalConfig, EvaluationRecord, evaluation_record, public
from rdlnav.evaluation.run import RunSpec
from rdlnav.evaluation.table import EXPERT
from rdlnav.world.spec import WorldSpec

__all__ = [
    "FIGURE",
    "RESULTS",
    "EvalError",
    "evaluate",
    "list_evaluations",
    "load_evaluation",
    "resolve_model",
]

RESULTS = "results.json"
FIGURE = "trajectories.png"
_ID = re.compile(r"^[A-Za-z0-9_.-]{1,200}$")


class EvalError(ValueError):
    """An evaluation cannot be run or found; the message names what is wrong."""


def resolve_model(ref: str, models_dir: Path) -> dict[str, str]:
    """`expert`, a model id or a model folder -> {"id", "kind", "path"}; checks it can drive."""
    if ref == EXPERT:
        return {"id": EXPERT, "kind": EXPERT, "path": EXPERT}
    from rdlnav.learning import LearnedController, load_record

    record = load_record(ref, models_dir)  # ModelError names the known ids
    LearnedController(record)  # refuses autoencoders and models of another feature layout
    return {"id": record.id, "kind": record.kind, "path": str(Path(record.path).resolve())}


def _specs(model: str, world: Path, cfg: EvalConfig) -> list[RunSpec]:
    """Run i starts from start pose `seed + i` with controller seed `seed + i`."""
    return [
        RunSpec(
            model=model,
            world=str(world),
            index=i,
            start=cfg.seed + i,
            seed=cfg.seed + i,
            steps=cfg.steps,
            mode=cfg.mode,
        )
        for i in range(cfg.runs)
    ]


def evaluate(
    model: str,
    world: str,
    *,
    models_dir: Path,
    worlds_dir: Path,
    runs: int = 5,
    steps: int = 1800,
    seed: int = 0,
    mode: str | None = None,
    workers: int | None = None,
    out_dir: Path | None = None,
    group: str | None = None,
    on_run: OnDone | None = None,
) -> EvaluationRecord:
    """Run the protocol and write results.json and trajectories.png; returns the record.

    Run i starts from start pose `seed + i` with controller seed `seed + i`: a different start
    point per run, the same ones for every controller evaluated with the same seed.
    """
    from rdlnav.world import load_world_spec, resolve_world_path

    if runs < 1 or steps < 1:
        raise EvalError(f"runs and steps must be positive, got runs={runs} steps={steps}")
    world_path = resolve_world_path(world, worlds_dir).resolve()
    spec = load_world_spec(world_path)
    m = resolve_model(model, models_dir)
    cfg = EvalConfig(runs=runs, steps=steps, seed=seed, mode=mode)
    eval_id = f"{m['id']}-{spec.name}-s{seed}-{runs}x{steps}" + (f"-{mode}" if mode else "")
    out = out_dir or models_dir / "evaluations" / eval_id
    t0 = time.perf_counter()
    results = run_many(_specs(m["path"], world_path, cfg), workers=workers, on_done=on_run)
    record = evaluation_record(
        eval_id=eval_id,
        model=m["id"],
        controller=m["kind"],
        world=spec.name,
        group=group,
        config=cfg,
        runs=results,
        wall_s=round(time.perf_counter() - t0, 2),
        path=str(out),
    )
    _write(record, spec, out)
    return record


def _write(record: EvaluationRecord, spec: WorldSpec, out: Path) -> None:
    """The evaluation's folder: its figure and its results.json."""
    out.mkdir(parents=True, exist_ok=True)
    cfg = record.config
    title = (
        f"{record.controller} {record.model} on {spec.name}: {cfg.runs} runs x {cfg.steps} "
        f"steps, falls {record.mean['failures']['falling']:.1f}/run"
    )
    draw_trajectories(spec, record.runs, out / FIGURE, title=title)
    (out / RESULTS).write_text(json.dumps(record.as_dict()))


def load_evaluation(eval_id: str, evals_dir: Path) -> dict[str, Any]:
    """A stored evaluation's results.json, with the folder it is in as "path"."""
    if not _ID.match(eval_id) or eval_id in (".", ".."):
        raise EvalError(f"not an evaluation id: {eval_id!r}")
    path = evals_dir / eval_id / RESULTS
    if not path.is_file():
        raise EvalError(f"no evaluation {eval_id!r} in {evals_dir}")
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise EvalError(f"{path}: cannot read: {e}") from None
    doc["path"] = str(path.parent)
    return doc


def list_evaluations(evals_dir: Path, *, world: str | None = None) -> list[dict[str, Any]]:
    """Every stored evaluation (public form), newest first; unreadable folders are skipped."""
    out = []
    for p in evals_dir.glob(f"*/{RESULTS}"):
        try:
            doc = load_evaluation(p.parent.name, evals_dir)
        except EvalError:
            continue
        if world is None or doc.get("world") == world:
            out.append(public(doc))
    return sorted(out, key=lambda d: d.get("created_at", ""), reverse=True)
