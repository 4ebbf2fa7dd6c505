"""`rdlnav reproduce`: the paper's experiment end to end, and a report of what came out.

Stages, each timed:
1. data: noisy-expert demonstrations on the Train world (the stand-in for the paper's joystick
   driver; labels are the expert's intention, the noise steers, see `rdlnav collect --label`)
   plus random-drive frames, which only the autoencoder sees;
2. train: an autoencoder per seed, the method (RDL) with every seed on each, and the one
   autoencoder kept whose RDL models validate best on the Train world
   (evaluation/autoencoder_choice.py); then every other controller kind with every seed;
3. eval: each seed's model drives from `starts_per_seed` start poses of the Test world (seed
   k from poses k, k + n, ... for n seeds), so no two seeds share a pose; the expert drives
   the same poses as a reference;
4. dagger (beyond the paper): from each seed's model of the `dagger_controllers`, a DAgger
   loop on the Train world (evaluation/dagger_stage.py); every round's model on the Test
   world; each loop's model (its round that validated best on the Train world) from all of
   Table I's poses; round 0's and each loop's model and the expert on the generated worlds;
5. report: REPORT.md (Table I beside the paper's, the claim check with intervals and
   p-values, the DAgger rounds and their targets, figures, environment, timings) and
   results.json.

Everything lives in the output folder (its own SQLite file and model registry), so a
reproduction never mixes with the user's recordings; its evaluations are also stored, under a
group named after the folder, where the evaluation page finds them.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from rdlnav.evaluation.autoencoder_choice import choose_autoencoder
from rdlnav.evaluation.dagger_stage import (
    CHOSEN,
    DaggerPlan,
    dagger_rounds,
    evaluate_rounds,
    run_loops,
)
from rdlnav.evaluation.executors import run_many
from rdlnav.evaluation.figure import draw_trajectories
from rdlnav.evaluation.progress import Count, Log, Tell
from rdlnav.evaluation.record import EvalConfig, evaluation_record
from rdlnav.evaluation.report import DAGGER_SUFFIX as _DAGGER
from rdlnav.evaluation.report import render_report
from rdlnav.evaluation.results import results_document, strip_path
from rdlnav.evaluation.run import RunSpec
from rdlnav.evaluation.stages import collect, train_all
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import EXPERT, label
from rdlnav.evaluation.targets import dagger_targets
from rdlnav.learning.kinds import ABLATIONS, END_TO_END, KINDS, METHOD, PAPER_KINDS
from rdlnav.world.spec import WorldSpec

__all__ = ["FULL", "QUICK", "ReproduceCfg", "reproduce"]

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
    starts_per_seed: int = 2
    controllers: tuple[str, ...] = (*PAPER_KINDS, *ABLATIONS)
    expert_reference: bool = True
    epochs: int | None = None  # None: each controller's own default (nets.py)
    autoencoder_epochs: int | None = None
    # One autoencoder per seed; the one whose METHOD models (every seed) validate best on the
    # Train world is kept (evaluation/autoencoder_choice.py). One seed: no choice, no drives.
    autoencoder_seeds: tuple[int, ...] = (0, 1, 2, 3)
    autoencoder_val_starts: tuple[int, ...] = (1,)
    autoencoder_val_steps: int = 1100  # a lap of the Train world, as a DAgger round's check
    workers: int | None = None  # None: one per core
    # Beyond the paper: DAgger loops from these kinds' models; () skips the stage.
    dagger_controllers: tuple[str, ...] = (METHOD, END_TO_END)
    dagger_rounds: int = 3
    dagger_frames_per_round: int = 940  # 3 x 940 driven steps: at most half the demos again
    # Plain DAgger (every visited frame labelled by the expert): on the Train world's
    # validation it cut falls and straying after one round where the gated loop did not
    # (docs/notes/dagger.md); the gated loop is what the drive page records.
    dagger_mode: str = "all"
    dagger_val_starts: tuple[int, ...] = (1,)  # Train-world validation poses, each round
    # A round's validation run: one lap of the Train world's 162 m route (about 0.16 m a
    # step) and a little more, so that it meets every pit of the route once.
    dagger_val_steps: int = 1100
    generated_worlds: tuple[str, ...] = ("gen:101", "gen:102", "gen:103")


FULL = ReproduceCfg()
QUICK = ReproduceCfg(
    demo_frames=480,
    episode_steps=120,
    random_frames=160,
    seeds=(0, 1),
    eval_steps=150,
    starts_per_seed=1,
    epochs=15,
    autoencoder_epochs=10,
    autoencoder_seeds=(0, 1),
    autoencoder_val_steps=150,
    dagger_controllers=(METHOD,),
    dagger_rounds=1,
    dagger_frames_per_round=120,
    dagger_val_steps=150,
    generated_worlds=("gen:101",),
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
    count: Count | None = None,
) -> dict[str, Any]:
    """Run the experiment into `out`; returns results.json's content. Lines go to `log`;
    each stage's finished runs and loops to `count` (default: lines to `log` as well)."""
    tell = Tell(log, count)
    test_path, test_spec = _prepare(cfg, out, worlds_dir)
    db, models_dir = out / "data.db", out / "models"
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    with _timed(timings, "data"):
        data = _collect(cfg, db, worlds_dir, log)
    with _timed(timings, "train"):
        models, choice = _train(cfg, db, models_dir, worlds_dir, log)
    with _timed(timings, "eval"):
        by_controller = _evaluate(cfg, models, test_path, test_spec.name, tell)
    beyond: dict[str, Any] = {}
    if cfg.dagger_controllers:
        with _timed(timings, "dagger"):
            places = _Places(db=db, models=models_dir, worlds=worlds_dir, test=test_path)
            beyond = _dagger(cfg, models, by_controller, places, tell)
    with _timed(timings, "report"):
        after_runs = beyond.pop("after_runs", {})
        on_test = {k: [r for r in v if r["world"] == test_spec.name] for k, v in after_runs.items()}
        figures = _figures(cfg, test_spec, by_controller | on_test, out)
        group = f"reproduce-{out.resolve().name}"
        if evaluations_dir is not None:
            _store(by_controller, models, cfg, test_spec.name, group, evaluations_dir, out)
            _store_dagger(cfg, after_runs, group, evaluations_dir, worlds_dir)
    timings["total"] = round(time.perf_counter() - t_all, 1)
    doc = results_document(
        asdict(cfg),
        by_controller,
        data=data,
        models=models,
        figures=figures,
        timings=timings,
        group=group,
    )
    if choice:
        doc["autoencoder_choice"] = choice
    doc |= beyond
    doc["dagger_targets"] = dagger_targets(doc)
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
    _world_names(cfg.generated_worlds, worlds_dir)
    return test_path, test_spec


def _world_names(worlds: tuple[str, ...], worlds_dir: Path) -> list[str]:
    """The names the worlds' runs carry (a generated world `gen:N` is named `gen-N`)."""
    from rdlnav.world import load_world_spec, resolve_world_path

    return [load_world_spec(resolve_world_path(w, worlds_dir)).name for w in worlds]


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


def _train(
    cfg: ReproduceCfg, db: Path, models_dir: Path, worlds_dir: Path, log: Log
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Every controller with every seed, sharing the autoencoder chosen on the Train world
    when any kind uses one; the models, and the choice's record ({} when none was made)."""
    from rdlnav.world import resolve_world_path

    log(f"train: {len(cfg.controllers)} controllers x {len(cfg.seeds)} seeds")
    common = {"db": db, "models_dir": models_dir, "epochs": cfg.epochs, "workers": cfg.workers}
    common |= {"autoencoder_epochs": cfg.autoencoder_epochs, "log": log}
    if not any(KINDS[c].uses_encoder for c in cfg.controllers):
        return train_all(cfg.controllers, cfg.seeds, **common), {}
    choice = choose_autoencoder(
        cfg.autoencoder_seeds,
        controller=METHOD,
        controller_seeds=cfg.seeds,
        train_world=resolve_world_path(cfg.train_world, worlds_dir).resolve(),
        val_starts=cfg.autoencoder_val_starts,
        val_steps=cfg.autoencoder_val_steps,
        **common,
    )
    kept = choice.models if METHOD in cfg.controllers else []
    models = train_all(
        cfg.controllers,
        cfg.seeds,
        **common,
        autoencoder_id=choice.autoencoder_id,
        trained=kept,
    )
    record = choice.as_dict(
        controller=METHOD, starts=cfg.autoencoder_val_starts, steps=cfg.autoencoder_val_steps
    )
    return models, record


def _specs(
    cfg: ReproduceCfg, models: list[dict[str, Any]], world: Path
) -> tuple[list[RunSpec], list[int | None]]:
    """Each model's runs, seed s from start poses s, s + n, ... (n seeds, `starts_per_seed`
    of them); then the expert's from the same poses. Beside each spec, the index of its model
    (None: the expert)."""
    n, per = len(cfg.seeds), cfg.starts_per_seed

    def runs(model: str, seed: int) -> list[RunSpec]:
        i = cfg.seeds.index(seed)
        return [
            RunSpec(
                model=model,
                world=str(world),
                index=i * per + j,
                start=seed + j * n,
                seed=seed,
                steps=cfg.eval_steps,
            )
            for j in range(per)
        ]

    specs: list[RunSpec] = []
    owners: list[int | None] = []
    for k, m in enumerate(models):
        specs += runs(m["path"], m["seed"])
        owners += [k] * per
    if cfg.expert_reference:
        for s in cfg.seeds:
            specs += runs(EXPERT, s)
            owners += [None] * per
    return specs, owners


def _evaluate(
    cfg: ReproduceCfg, models: list[dict[str, Any]], world: Path, world_name: str, tell: Tell
) -> Runs:
    """Every run on the Test world, grouped by controller kind, each with its model's id."""
    specs, owners = _specs(cfg, models, world)
    tell.log(f"eval: {len(specs)} runs of {cfg.eval_steps} steps on {world_name}")
    done = [0]

    def on_done(_r: dict[str, Any]) -> None:
        done[0] += 1
        tell.done("eval", done[0], len(specs))

    results = run_many(specs, workers=cfg.workers, on_done=on_done)
    by_controller: Runs = {}
    for owner, r in zip(owners, results, strict=True):
        kind = EXPERT if owner is None else models[owner]["controller"]
        r = r | {"model_id": None if owner is None else models[owner]["model_id"]}
        by_controller.setdefault(kind, []).append(r)
    return by_controller


@dataclass(frozen=True, kw_only=True)
class _Places:
    """A reproduction's database, model registry, worlds folder and Test world file."""

    db: Path
    models: Path
    worlds: Path
    test: Path


def _dagger(
    cfg: ReproduceCfg, models: list[dict[str, Any]], table_runs: Runs, at: _Places, tell: Tell
) -> dict[str, Any]:
    """The DAgger loops and their models' runs: results.json's "dagger" rows (one per kind
    and round, one per kind for its loops' chosen rounds, and the expert's), each loop's
    rounds, and the chosen rounds' runs for their trajectory figures and evaluations."""
    plan = DaggerPlan(
        controllers=cfg.dagger_controllers,
        rounds=cfg.dagger_rounds,
        frames_per_round=cfg.dagger_frames_per_round,
        episode_steps=cfg.episode_steps,
        mode=cfg.dagger_mode,
        val_starts=cfg.dagger_val_starts,
        val_steps=cfg.dagger_val_steps,
        eval_steps=cfg.eval_steps,
        epochs=cfg.epochs,
        test_world=str(at.test),
        test_starts=cfg.starts_per_seed,
        other_worlds=cfg.generated_worlds,
    )
    loops = run_loops(
        plan,
        models,
        db=at.db,
        models_dir=at.models,
        worlds_dir=at.worlds,
        workers=cfg.workers,
        tell=tell,
    )
    runs = evaluate_rounds(
        plan, loops, seeds=cfg.seeds, models_dir=at.models, workers=cfg.workers, tell=tell
    )
    names = _world_names(cfg.generated_worlds, at.worlds)
    rows = dagger_rounds(loops, runs, table_runs, names)
    return {
        "dagger": rows,
        "generated_world_names": names,
        "dagger_loops": loops,
        "dagger_runs": {f"{k}@{r}": [strip_path(x) for x in v] for (k, r), v in runs.items()},
        "after_runs": {k + _DAGGER: runs[(k, CHOSEN)] for k in cfg.dagger_controllers},
    }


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
            title=f"{_name(cfg, kind)} on {spec.name}: {len(runs)} runs x "
            f"{cfg.eval_steps} steps; falls {f['falling']:.1f}/run, too near "
            f"{f['too_near_wall']:.1f}/run",
        )
        figures[kind] = str(fig.relative_to(out))
    return figures


def _name(cfg: ReproduceCfg, key: str) -> str:
    """A figure's controller: its label, or "<label> after DAgger (best of K rounds)"."""
    if not key.endswith(_DAGGER):
        return label(key)
    n = cfg.dagger_rounds
    return (
        f"{label(key.removesuffix(_DAGGER))} after DAgger (best of {n} round" + "s" * (n > 1) + ")"
    )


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
            model=f"{kind} x{len(ids)} seeds" if ids else EXPERT,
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


def _store_dagger(
    cfg: ReproduceCfg, after_runs: Runs, group: str, evaluations_dir: Path, worlds_dir: Path
) -> None:
    """One evaluation per DAgger kind: its loops' chosen models on every world they drove,
    with a trajectory figure per world, for the evaluation page."""
    from rdlnav.evaluation.evaluate import write_evaluation
    from rdlnav.world import load_world_spec, resolve_world_path

    worlds = (cfg.test_world, *cfg.generated_worlds)
    specs = [load_world_spec(resolve_world_path(w, worlds_dir)) for w in worlds]
    for key, runs in after_runs.items():
        record = evaluation_record(
            eval_id=f"{group}-{key}",
            model=f"{_name(cfg, key)} x{len(cfg.seeds)} seeds",
            models=sorted({r["model_id"] for r in runs}),
            controller=key.removesuffix(_DAGGER),
            world="+".join(s.name for s in specs),
            worlds=[s.name for s in specs],
            group=group,
            config=EvalConfig(runs=len(runs), steps=cfg.eval_steps, seed=cfg.seeds[0]),
            runs=runs,
        )
        write_evaluation(record, specs, evaluations_dir / record.id)
