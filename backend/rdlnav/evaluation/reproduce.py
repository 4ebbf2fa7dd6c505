"""`rdlnav reproduce`: the paper's experiment end to end, and a report of what came out.

Stages, each timed:
1. data: noisy-expert demonstrations on the Train world (the stand-in for the paper's joystick
   driver; labels are the expert's intention, the noise steers, see `rdlnav collect --label`)
   plus random-drive frames, which only the autoencoder sees;
2. train: one autoencoder, then every controller kind with every seed;
3. eval: each seed's model drives one run on the Test world from its own start pose (run k
   from start pose k), so each controller has as many independent runs as seeds; the expert
   drives the same start poses as a reference;
4. report: REPORT.md (Table I beside the paper's, the claim check, figures, environment,
   timings) and results.json.

Everything lives in the output folder (its own SQLite file and model registry), so a
reproduction never mixes with the user's recordings; its evaluations are also stored, under a
group named after the folder, where the evaluation page finds them.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rdlnav.evaluation.executors import run_many
from rdlnav.evaluation.figure import draw_trajectories
from rdlnav.evaluation.record import EvalConfig, evaluation_record
from rdlnav.evaluation.report import render_report
from rdlnav.evaluation.run import RunSpec
from rdlnav.evaluation.stages import collect, train_all
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import EXPERT, PAPER, check_claim, label, table_one
from rdlnav.learning.kinds import ABLATIONS, PAPER_KINDS
from rdlnav.world.spec import WorldSpec

__all__ = ["FULL", "QUICK", "ReproduceCfg", "reproduce"]

Log = Callable[[str], None]
Runs = dict[str, list[dict[str, Any]]]


@dataclass(frozen=True, kw_only=True)
class ReproduceCfg:
    """The experiment's sizes; FULL is the paper's protocol, QUICK a small run for CI."""

    train_world: str = "train"
    test_world: str = "test"
    demo_frames: int = 5640  # the paper's training set size
    episode_steps: int = 470
    noise: float = 0.5
    random_frames: int = 2000
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    eval_steps: int = 1800
    controllers: tuple[str, ...] = (*PAPER_KINDS, *ABLATIONS)
    expert_reference: bool = True
    epochs: int | None = None  # None: each controller's own default (nets.py)
    autoencoder_epochs: int | None = None
    workers: int | None = None  # None: one per core


FULL = ReproduceCfg()
QUICK = ReproduceCfg(
    demo_frames=480,
    episode_steps=120,
    random_frames=160,
    seeds=(0, 1),
    eval_steps=150,
    epochs=15,
    autoencoder_epochs=10,
)


def _stderr(msg: str) -> None:
    print(f"reproduce: {msg}", file=sys.stderr, flush=True)


@contextmanager
def _timed(timings: dict[str, float], stage: str) -> Iterator[None]:
    """Record how long the block took, in seconds, as `timings[stage]`."""
    t0 = time.perf_counter()
    yield
    timings[stage] = round(time.perf_counter() - t0, 1)


def reproduce(
    cfg: ReproduceCfg,
    out: Path,
    *,
    worlds_dir: Path,
    evaluations_dir: Path | None = None,
    log: Log = _stderr,
) -> dict[str, Any]:
    """Run the experiment into `out`; returns results.json's content."""
    test_path, test_spec = _prepare(cfg, out, worlds_dir)
    db, models_dir = out / "data.db", out / "models"
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    with _timed(timings, "data"):
        data = _collect(cfg, db, worlds_dir, log)
    with _timed(timings, "train"):
        models = _train(cfg, db, models_dir, log)
    with _timed(timings, "eval"):
        by_controller = _evaluate(cfg, models, test_path, test_spec.name, log)
    with _timed(timings, "report"):
        figures = _figures(cfg, test_spec, by_controller, out)
        group = f"reproduce-{out.resolve().name}"
        if evaluations_dir is not None:
            _store(by_controller, models, cfg, test_spec.name, group, evaluations_dir, out)
    timings["total"] = round(time.perf_counter() - t_all, 1)
    doc = _results(cfg, by_controller, data, models, figures, timings, group)
    (out / "results.json").write_text(json.dumps(doc, indent=1))
    (out / "REPORT.md").write_text(render_report(doc, test_spec))
    log(f"done in {timings['total']:.0f} s: {out / 'REPORT.md'}")
    return doc


def _prepare(cfg: ReproduceCfg, out: Path, worlds_dir: Path) -> tuple[Path, WorldSpec]:
    """A new output folder, and the Test world's file and layout; both worlds must exist."""
    from rdlnav.world import load_world_spec, resolve_world_path

    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out} is not empty; pass a new or empty folder with --out")
    out.mkdir(parents=True, exist_ok=True)
    test_path = resolve_world_path(cfg.test_world, worlds_dir).resolve()
    test_spec = load_world_spec(test_path)
    resolve_world_path(cfg.train_world, worlds_dir)  # fail before an hour of work, not after
    return test_path, test_spec


def _collect(cfg: ReproduceCfg, db: Path, worlds_dir: Path, log: Log) -> dict[str, int]:
    log(f"data: {cfg.demo_frames} noisy-expert and {cfg.random_frames} random frames")
    return collect(
        cfg.train_world,
        db,
        worlds_dir=worlds_dir,
        demo_frames=cfg.demo_frames,
        random_frames=cfg.random_frames,
        episode_steps=cfg.episode_steps,
        noise=cfg.noise,
    )


def _train(cfg: ReproduceCfg, db: Path, models_dir: Path, log: Log) -> list[dict[str, Any]]:
    log(f"train: {len(cfg.controllers)} controllers x {len(cfg.seeds)} seeds")
    return train_all(
        cfg.controllers,
        cfg.seeds,
        db=db,
        models_dir=models_dir,
        epochs=cfg.epochs,
        autoencoder_epochs=cfg.autoencoder_epochs,
        workers=cfg.workers,
        log=log,
    )


def _specs(
    cfg: ReproduceCfg, models: list[dict[str, Any]], world: Path
) -> tuple[list[RunSpec], list[int | None]]:
    """One run per model, seed s from start pose s; then the expert's from the same poses.
    Beside each spec, the index of its model (None: the expert)."""

    def spec(model: str, run: int, seed: int) -> RunSpec:
        return RunSpec(
            model=model, world=str(world), index=run, start=seed, seed=seed, steps=cfg.eval_steps
        )

    specs = [spec(m["path"], cfg.seeds.index(m["seed"]), m["seed"]) for m in models]
    owners: list[int | None] = list(range(len(models)))
    if cfg.expert_reference:
        specs += [spec(EXPERT, run, s) for run, s in enumerate(cfg.seeds)]
        owners += [None] * len(cfg.seeds)
    return specs, owners


def _evaluate(
    cfg: ReproduceCfg, models: list[dict[str, Any]], world: Path, world_name: str, log: Log
) -> Runs:
    """Every run on the Test world, grouped by controller kind, each with its model's id."""
    specs, owners = _specs(cfg, models, world)
    log(f"eval: {len(specs)} runs of {cfg.eval_steps} steps on {world_name}")
    done = [0]

    def on_done(_r: dict[str, Any]) -> None:
        done[0] += 1
        log(f"eval: {done[0]}/{len(specs)} runs done")

    results = run_many(specs, workers=cfg.workers, on_done=on_done)
    by_controller: Runs = {}
    for owner, r in zip(owners, results, strict=True):
        kind = EXPERT if owner is None else models[owner]["controller"]
        r = r | {"model_id": None if owner is None else models[owner]["model_id"]}
        by_controller.setdefault(kind, []).append(r)
    return by_controller


def _figures(cfg: ReproduceCfg, spec: WorldSpec, by_controller: Runs, out: Path) -> dict[str, str]:
    """One trajectory figure per controller under `out`/figures; their paths from `out`."""
    figures = {}
    for kind, runs in by_controller.items():
        fig = out / "figures" / f"{kind}.png"
        f = summarize(runs)["mean"]["failures"]
        draw_trajectories(
            spec,
            runs,
            fig,
            title=f"{label(kind)} on {spec.name}: {len(runs)} runs x "
            f"{cfg.eval_steps} steps; falls {f['falling']:.1f}/run, too near "
            f"{f['too_near_wall']:.1f}/run",
        )
        figures[kind] = str(fig.relative_to(out))
    return figures


def _store(
    by_controller: Runs,
    models: list[dict[str, Any]],
    cfg: ReproduceCfg,
    world: str,
    group: str,
    evaluations_dir: Path,
    out: Path,
) -> None:
    """One evaluation per controller (its runs are the seeds' runs), for the evaluation page."""
    from rdlnav.evaluation.evaluate import FIGURE, RESULTS

    for kind, runs in by_controller.items():
        ids = [m["model_id"] for m in models if m["controller"] == kind]
        record = evaluation_record(
            eval_id=f"{group}-{kind}",
            model=f"{kind} x{len(runs)} seeds" if ids else EXPERT,
            models=ids,
            controller=kind,
            world=world,
            group=group,
            config=EvalConfig(runs=len(runs), steps=cfg.eval_steps, seed=cfg.seeds[0]),
            runs=runs,
        )
        folder = evaluations_dir / record.id
        folder.mkdir(parents=True, exist_ok=True)
        (folder / RESULTS).write_text(json.dumps(record.as_dict()))
        # The figure was drawn once into the report folder; the page reads this copy.
        shutil.copyfile(out / "figures" / f"{kind}.png", folder / FIGURE)


def _environment() -> dict[str, Any]:
    import mujoco
    import numpy
    import torch

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "torch": torch.__version__,
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
    }


def _results(
    cfg: ReproduceCfg,
    by_controller: Runs,
    data: dict[str, int],
    models: list[dict[str, Any]],
    figures: dict[str, str],
    timings: dict[str, float],
    group: str,
) -> dict[str, Any]:
    """results.json: every run without its path, the table, the claim, how it was made."""
    table = table_one(by_controller)
    return {
        "controllers": {
            k: {"runs": [_strip(r) for r in runs], **summarize(runs)}
            for k, runs in by_controller.items()
        },
        "paper": PAPER,
        "table": table,
        "claim": check_claim(table),
        "config": asdict(cfg),
        "data": data,
        "models": [{k: v for k, v in m.items() if k != "path"} for m in models],
        "figures": figures,
        "timings_s": timings,
        "environment": _environment(),
        "group": group,
        "created_at": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def _strip(run: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in run.items() if k != "path"}
