"""One evaluation: a controller, one world or several, N runs on each; its results file, its
figures, the store of all.

An evaluation lives in a folder of its own (by default `models/evaluations/<id>/`) holding
`results.json`, `trajectories.png` (its first world) and `trajectories-<world>.png` for any
other world. Its id names what it depends on
(`<model>-<world>[+<world>...]-s<seed>-<runs>x<steps>`, or `...-at<starts>-x<steps>` with chosen
start poses), so evaluating the same model again with the same seed rewrites the same folder
with the same numbers. The leaderboard and the Table I view read these folders; nothing else is
needed to rebuild them.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections.abc import Mapping, Sequence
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
    "figure_file",
    "list_evaluations",
    "load_evaluation",
    "resolve_model",
    "write_evaluation",
]

RESULTS = "results.json"
FIGURE = "trajectories.png"
_ID = re.compile(r"^[A-Za-z0-9_.+-]{1,200}$")
MAX_WORLDS = 16  # worlds in one evaluation
MAX_STARTS = 100  # start poses per world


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


def _starts(cfg: EvalConfig) -> list[int]:
    """The start poses of each world's runs: the chosen ones, else seed, seed + 1, ..."""
    if cfg.starts is not None:
        return list(cfg.starts)
    return list(range(cfg.seed, cfg.seed + cfg.runs))


def _specs(model: str, worlds: Sequence[Path], cfg: EvalConfig) -> list[RunSpec]:
    """World by world, one run from each start pose; run i (counted over all worlds) has
    controller seed `seed + i`, so every run is a seed of its own."""
    specs: list[RunSpec] = []
    for world in worlds:
        for start in _starts(cfg):
            i = len(specs)
            specs.append(
                RunSpec(
                    model=model,
                    world=str(world),
                    index=i,
                    start=start,
                    seed=cfg.seed + i,
                    steps=cfg.steps,
                    mode=cfg.mode,
                )
            )
    return specs


def _worlds(world: str | Sequence[str], worlds_dir: Path) -> list[tuple[Path, WorldSpec]]:
    """Each world's file and layout; refuses none, too many, and the same world twice."""
    from rdlnav.world import load_world_spec, resolve_world_path

    refs = [world] if isinstance(world, str) else list(world)
    if not 1 <= len(refs) <= MAX_WORLDS:
        raise EvalError(f"give 1 to {MAX_WORLDS} worlds, got {len(refs)}")
    out = []
    for ref in refs:
        path = resolve_world_path(ref, worlds_dir).resolve()
        out.append((path, load_world_spec(path)))
    names = [spec.name for _, spec in out]
    if len(set(names)) < len(names):
        raise EvalError(f"a world is named twice: {', '.join(names)}")
    return out


def _check(runs: int, steps: int, starts: Sequence[int] | None) -> None:
    """Refuse counts below one and start poses that are not indices."""
    if runs < 1 or steps < 1:
        raise EvalError(f"runs and steps must be positive, got runs={runs} steps={steps}")
    if starts is None:
        return
    if not 1 <= len(starts) <= MAX_STARTS:
        raise EvalError(f"give 1 to {MAX_STARTS} start poses, got {len(starts)}")
    if bad := [s for s in starts if s < 0]:
        raise EvalError(f"start poses are indices from 0, got {bad}")


def _eval_id(model_id: str, names: Sequence[str], cfg: EvalConfig) -> str:
    """`<model>-<world>[+<world>...]-s<seed>-<runs>x<steps>`, or with chosen start poses
    `...-at<start>_<start>...-x<steps>`; a long one ends in a digest of itself."""
    runs = f"s{cfg.seed}-{cfg.runs}x{cfg.steps}"
    if cfg.starts is not None:
        runs = f"at{'_'.join(map(str, cfg.starts))}-x{cfg.steps}"
    eval_id = f"{model_id}-{'+'.join(names)}-{runs}" + (f"-{cfg.mode}" if cfg.mode else "")
    if len(eval_id) > 200:
        eval_id = eval_id[:150] + "-" + hashlib.sha1(eval_id.encode()).hexdigest()[:12]
    return eval_id


def evaluate(
    model: str,
    world: str | Sequence[str],
    *,
    models_dir: Path,
    worlds_dir: Path,
    runs: int = 5,
    steps: int = 1800,
    seed: int = 0,
    starts: Sequence[int] | None = None,
    mode: str | None = None,
    workers: int | None = None,
    out_dir: Path | None = None,
    group: str | None = None,
    on_run: OnDone | None = None,
) -> EvaluationRecord:
    """Run the protocol on one world or several and write results.json and a trajectory
    figure per world; returns the record.

    Each world gets one run from each start pose: `starts`, else seed, seed + 1, ... (`runs`
    of them), the same ones for every controller evaluated with the same seed.
    """
    _check(runs, steps, starts)
    worlds = _worlds(world, worlds_dir)
    names = [spec.name for _, spec in worlds]
    m = resolve_model(model, models_dir)
    chosen = list(starts) if starts is not None else None
    cfg = EvalConfig(
        runs=len(chosen) if chosen else runs, steps=steps, seed=seed, mode=mode, starts=chosen
    )
    eval_id = _eval_id(m["id"], names, cfg)
    out = out_dir or models_dir / "evaluations" / eval_id
    t0 = time.perf_counter()
    specs = _specs(m["path"], [path for path, _ in worlds], cfg)
    results = run_many(specs, workers=workers, on_done=on_run)
    record = evaluation_record(
        eval_id=eval_id,
        model=m["id"],
        controller=m["kind"],
        world="+".join(names),
        worlds=names if len(names) > 1 else None,
        group=group,
        config=cfg,
        runs=results,
        wall_s=round(time.perf_counter() - t0, 2),
        path=str(out),
    )
    write_evaluation(record, [spec for _, spec in worlds], out)
    return record


def figure_file(doc: Mapping[str, Any], world: str | None = None) -> str:
    """The file name of an evaluation's trajectory figure on `world` (default: its first)."""
    names = doc.get("worlds") or [doc["world"]]
    if world is None or world == names[0]:
        return FIGURE
    if world not in names:
        raise EvalError(f"evaluation {doc['id']!r} has no runs on world {world!r}")
    return f"trajectories-{world}.png"


def write_evaluation(record: EvaluationRecord, specs: Sequence[WorldSpec], out: Path) -> None:
    """The evaluation's folder `out`: a figure per world (`specs`, first the record's first
    world) and its results.json."""
    from rdlnav.evaluation.stats import summarize

    out.mkdir(parents=True, exist_ok=True)
    cfg, doc = record.config, record.as_dict()
    for spec in specs:
        runs = [r for r in record.runs if r.get("world", spec.name) == spec.name]
        falls = summarize(runs)["mean"]["failures"]["falling"]
        title = (
            f"{record.controller} {record.model} on {spec.name}: {len(runs)} runs x "
            f"{cfg.steps} steps, falls {falls:.1f}/run"
        )
        draw_trajectories(spec, runs, out / figure_file(doc, spec.name), title=title)
    (out / RESULTS).write_text(json.dumps(doc))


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
    """Every stored evaluation (public form), newest first, with `world` those with runs on it;
    unreadable folders are skipped."""
    out = []
    for p in evals_dir.glob(f"*/{RESULTS}"):
        try:
            doc = load_evaluation(p.parent.name, evals_dir)
        except EvalError:
            continue
        if world is None or world in (doc.get("worlds") or [doc.get("world")]):
            out.append(public(doc))
    return sorted(out, key=lambda d: d.get("created_at", ""), reverse=True)
