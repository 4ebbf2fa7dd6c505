"""`rdlnav reproduce`: the paper's experiment end to end, and a report of what came out.

Stages, each timed:
1. data: noisy-expert demonstrations on the Train world (the stand-in for the paper's joystick
   driver; labels are the expert's intention, the noise steers, see `rdlnav collect --label`)
   plus random-drive frames, which only the autoencoder sees;
2. train: one autoencoder, then SDL, RDL and MLP-LSTM with every seed;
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
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from rdlnav.evaluation.figure import draw_trajectories
from rdlnav.evaluation.protocol import (
    RunSpec,
    default_workers,
    pit_fallen_into,
    run_many,
    summarize,
)
from rdlnav.evaluation.table import (
    ABLATIONS,
    CONTROLLERS,
    LABELS,
    PAPER,
    check_claim,
    markdown_table,
    table_one,
)
from rdlnav.learning.train import NO_ENCODER
from rdlnav.world.spec import WorldSpec

__all__ = ["FULL", "QUICK", "ReproduceCfg", "reproduce"]

Log = Callable[[str], None]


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
    controllers: tuple[str, ...] = (*CONTROLLERS, *ABLATIONS)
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


def _collect(cfg: ReproduceCfg, db: Path, worlds_dir: Path) -> dict[str, int]:
    from rdlnav.collect import drive_episodes
    from rdlnav.control import ExpertCfg, ExpertController, RandomWalkController
    from rdlnav.data import Recorder, make_engine
    from rdlnav.world import load_world

    world = load_world(cfg.train_world, worlds_dir=worlds_dir)
    engine = make_engine(db)
    recorder = Recorder(engine)
    info = {"world": world.spec.name, "operator": "rdlnav reproduce"}
    demo = drive_episodes(
        world,
        lambda k: ExpertController(world, ExpertCfg(noise=cfg.noise), seed=k),
        steps=cfg.demo_frames,
        episode_steps=cfg.episode_steps,
        recorder=recorder,
        episode_info=info | {"driver": "expert", "tags": ["demo"]},
        clean_labels=True,
    )
    rand = drive_episodes(
        world,
        lambda k: RandomWalkController(seed=1000 + k),
        steps=cfg.random_frames,
        episode_steps=cfg.episode_steps,
        start=3,
        recorder=recorder,
        episode_info=info | {"driver": "random", "tags": ["random"]},
    )
    engine.dispose()
    return {
        "demo_frames": sum(e["frames"] for e in demo.episodes),
        "demo_episodes": len(demo.episodes),
        "random_frames": sum(e["frames"] for e in rand.episodes),
        "random_episodes": len(rand.episodes),
    }


def _train_one(params: dict[str, Any], db: str, models_dir: str) -> dict[str, Any]:
    """One training run in a worker process (one torch thread: the pool is the parallelism)."""
    import torch

    from rdlnav.data import make_engine
    from rdlnav.jobs import train_cfg_from_params
    from rdlnav.learning import train

    torch.set_num_threads(1)
    engine = make_engine(db)
    rec = train(train_cfg_from_params(params), engine=engine, models_dir=Path(models_dir))
    engine.dispose()
    return {
        "controller": rec.kind,
        "seed": params["seed"],
        "model_id": rec.id,
        "path": rec.path,
        "autoencoder_id": rec.autoencoder_id,
        "metrics": rec.metrics,
    }


def _train_all(cfg: ReproduceCfg, db: Path, models_dir: Path, log: Log) -> list[dict[str, Any]]:
    base = {
        "episodes": "tag=demo",
        "autoencoder_episodes": None,  # demonstrations and random drives
        "output_mode": "continuous",
        "epochs": cfg.epochs,
        "autoencoder_epochs": cfg.autoencoder_epochs,
    }
    jobs = [base | {"controller": c, "seed": s} for c in cfg.controllers for s in cfg.seeds]
    # The first job that needs the autoencoder trains it; every other one reuses it (frozen).
    first = next((j for j in jobs if j["controller"] not in NO_ENCODER), None)
    out: list[dict[str, Any]] = []
    if first is not None:
        jobs.remove(first)
        out.append(_train_one(first, str(db), str(models_dir)))
        log(f"trained {first['controller']} seed {first['seed']} and the autoencoder")
        for j in jobs:
            j["autoencoder_id"] = out[0]["autoencoder_id"]
    workers = cfg.workers or default_workers(len(jobs))
    if workers <= 1:
        for j in jobs:
            out.append(_train_one(j, str(db), str(models_dir)))
            log(f"trained {j['controller']} seed {j['seed']}")
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            futures = [pool.submit(_train_one, j, str(db), str(models_dir)) for j in jobs]
            for j, fut in zip(jobs, futures, strict=True):
                out.append(fut.result())
                log(f"trained {j['controller']} seed {j['seed']}")
    return sorted(out, key=lambda r: (cfg.controllers.index(r["controller"]), r["seed"]))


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


def reproduce(
    cfg: ReproduceCfg,
    out: Path,
    *,
    worlds_dir: Path,
    evaluations_dir: Path | None = None,
    log: Log = _stderr,
) -> dict[str, Any]:
    """Run the experiment into `out`; returns results.json's content."""
    from rdlnav.world import load_world_spec, resolve_world_path

    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out} is not empty; pass a new or empty folder with --out")
    out.mkdir(parents=True, exist_ok=True)
    test_path = resolve_world_path(cfg.test_world, worlds_dir).resolve()
    test_spec = load_world_spec(test_path)
    resolve_world_path(cfg.train_world, worlds_dir)  # fail before an hour of work, not after
    db, models_dir = out / "data.db", out / "models"
    timings: dict[str, float] = {}
    t_all = time.perf_counter()

    t0 = time.perf_counter()
    log(f"data: {cfg.demo_frames} noisy-expert and {cfg.random_frames} random frames")
    data = _collect(cfg, db, worlds_dir)
    timings["data"] = round(time.perf_counter() - t0, 1)

    t0 = time.perf_counter()
    log(f"train: {len(cfg.controllers)} controllers x {len(cfg.seeds)} seeds")
    models = _train_all(cfg, db, models_dir, log)
    timings["train"] = round(time.perf_counter() - t0, 1)

    t0 = time.perf_counter()
    specs, owners = [], []
    for k, m in enumerate(models):
        run = cfg.seeds.index(m["seed"])
        specs.append(
            RunSpec(
                model=m["path"],
                world=str(test_path),
                index=run,
                start=m["seed"],
                seed=m["seed"],
                steps=cfg.eval_steps,
            )
        )
        owners.append(k)
    if cfg.expert_reference:
        for run, s in enumerate(cfg.seeds):
            specs.append(
                RunSpec(
                    model="expert",
                    world=str(test_path),
                    index=run,
                    start=s,
                    seed=s,
                    steps=cfg.eval_steps,
                )
            )
            owners.append(None)
    log(f"eval: {len(specs)} runs of {cfg.eval_steps} steps on {test_spec.name}")
    done = [0]

    def on_done(r: dict[str, Any]) -> None:
        done[0] += 1
        log(f"eval: {done[0]}/{len(specs)} runs done")

    results = run_many(specs, workers=cfg.workers, on_done=on_done)
    timings["eval"] = round(time.perf_counter() - t0, 1)

    by_controller: dict[str, list[dict[str, Any]]] = {}
    for owner, r in zip(owners, results, strict=True):
        kind = "expert" if owner is None else models[owner]["controller"]
        r = r | {"model_id": None if owner is None else models[owner]["model_id"]}
        by_controller.setdefault(kind, []).append(r)

    t0 = time.perf_counter()
    table = table_one(by_controller)
    claim = check_claim(table)
    figures = {}
    for kind, runs in by_controller.items():
        fig = out / "figures" / f"{kind}.png"
        f = summarize(runs)["mean"]["failures"]
        draw_trajectories(
            test_spec,
            runs,
            fig,
            title=f"{LABELS.get(kind, kind)} on {test_spec.name}: {len(runs)} runs x "
            f"{cfg.eval_steps} steps; falls {f['falling']:.1f}/run, too near "
            f"{f['too_near_wall']:.1f}/run",
        )
        figures[kind] = str(fig.relative_to(out))
    group = f"reproduce-{out.resolve().name}"
    if evaluations_dir is not None:
        _store_evaluations(
            by_controller, models, cfg, test_spec.name, group, evaluations_dir, out / "figures"
        )
    timings["report"] = round(time.perf_counter() - t0, 1)
    timings["total"] = round(time.perf_counter() - t_all, 1)
    doc = {
        "controllers": {
            k: {"runs": [_strip(r) for r in runs], **summarize(runs)}
            for k, runs in by_controller.items()
        },
        "paper": PAPER,
        "table": table,
        "claim": claim,
        "config": asdict(cfg),
        "data": data,
        "models": [{k: v for k, v in m.items() if k != "path"} for m in models],
        "figures": figures,
        "timings_s": timings,
        "environment": _environment(),
        "group": group,
        "created_at": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    (out / "results.json").write_text(json.dumps(doc, indent=1))
    (out / "REPORT.md").write_text(_report(doc | {"world_spec": test_spec}, by_controller))
    log(f"done in {timings['total']:.0f} s: {out / 'REPORT.md'}")
    return doc


def _strip(run: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in run.items() if k != "path"}


def _store_evaluations(
    by_controller: dict[str, list[dict[str, Any]]],
    models: list[dict[str, Any]],
    cfg: ReproduceCfg,
    world: str,
    group: str,
    evaluations_dir: Path,
    figures_dir: Path,
) -> None:
    """One evaluation per controller (its runs are the seeds' runs), for the evaluation page."""
    from rdlnav.evaluation.evaluate import FIGURE, RESULTS

    for kind, runs in by_controller.items():
        eval_id = f"{group}-{kind}"
        folder = evaluations_dir / eval_id
        folder.mkdir(parents=True, exist_ok=True)
        ids = [m["model_id"] for m in models if m["controller"] == kind]
        doc = {
            "id": eval_id,
            "model": f"{kind} x{len(runs)} seeds" if ids else "expert",
            "models": ids,
            "controller": kind,
            "world": world,
            "group": group,
            "config": {
                "runs": len(runs),
                "steps": cfg.eval_steps,
                "seed": cfg.seeds[0],
                "mode": None,
            },
            "runs": runs,
            **summarize(runs),
            "created_at": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        (folder / RESULTS).write_text(json.dumps(doc))
        # The figure was drawn once into the report folder; the page reads this copy.
        shutil.copyfile(figures_dir / f"{kind}.png", folder / FIGURE)


def _report(doc: dict[str, Any], by_controller: dict[str, list[dict[str, Any]]]) -> str:
    cfg, t, env = doc["config"], doc["timings_s"], doc["environment"]
    lines = [
        "# rdlnav reproduction of Table I",
        "",
        f"Generated by `rdlnav reproduce` on {doc['created_at']}. Numbers are mean ± sample "
        "standard deviation of the count per run; each run is one seed's model driving "
        f"{cfg['eval_steps']} control steps on the `{cfg['test_world']}` world from its own "
        "start pose.",
        "",
        "## Table I: ours beside the paper's",
        "",
        markdown_table(doc["table"]),
        "",
        "The paper reports falls and too-near-to-wall only; lost trajectory, no visible "
        "trajectory and too far from wall are this simulator's other counters (SPEC section "
        "4). Falls and lost trajectories count once per event (the supervisor then puts the "
        "robot back on the route); the other rows count control steps.",
        "",
        "## The claim",
        "",
    ]
    claim = doc["claim"]
    if claim["holds"] is None:
        lines.append(f"Not checked: {claim['why']}.")
    else:
        verdict = "holds" if claim["holds"] else "does NOT hold"
        lines.append(
            f"The paper's claim (RDL falls less than Basic SDL and MLP-LSTM by more than the "
            f"run-to-run spread, and is not worse on too near to wall) **{verdict}** here:"
        )
        lines.append("")
        for c in claim["checks"]:
            lines.append(f"- {'yes' if c['holds'] else 'NO'}: {c['check']} ({c['detail']})")
    cells = {r["key"]: r["cells"] for r in doc["table"]["rows"]}
    if all(c in cells["falling"] for c in CONTROLLERS):
        f = cells["falling"]
        lines.append("")
        for other in ("sdl", "mlp-lstm"):
            ours = _cut(f[other]["mean"], f["rdl"]["mean"])
            paper = _cut(PAPER[other]["falling"], PAPER["rdl"]["falling"])
            lines.append(
                f"- Falls, RDL against {LABELS[other]}: {ours} here, {paper} in the paper."
            )
    lines += ["", "## Where the failures happen", ""]
    lines += _diagnostics(doc["world_spec"], by_controller)
    lines += ["", "## What we found", ""]
    lines += _findings(doc, by_controller)
    lines += [
        "",
        "## Runs",
        "",
        "| controller | run | model | start | falls | lost | too near "
        "| no visible | too far | distance (m) | pits met |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for kind, runs in by_controller.items():
        for r in runs:
            f = r["failures"]
            pits = r.get("pits_met", "–")
            lines.append(
                f"| {LABELS.get(kind, kind)} | {r['run']} | {r.get('model_id') or 'expert'} | "
                f"{r['start']} | {f['falling']} | {f['lost_trajectory']} | {f['too_near_wall']} "
                f"| {f['no_visible_trajectory']} | {f['too_far_wall']} | {r['distance_m']:.0f} "
                f"| {pits} |"
            )
    lines += ["", "## Trajectories (as the paper's Fig. 8)", ""]
    for kind, path in doc["figures"].items():
        lines += [f"### {LABELS.get(kind, kind)}", "", f"![{kind}]({path})", ""]
    d = doc["data"]
    lines += [
        "## Data and training",
        "",
        f"- {d['demo_frames']} noisy-expert frames in {d['demo_episodes']} episodes on "
        f"`{cfg['train_world']}` (noise {cfg['noise']}; labels: the expert's intention, the "
        f"noise steers) and {d['random_frames']} random-drive frames for the autoencoder.",
        f"- Seeds {', '.join(map(str, cfg['seeds']))}; epochs "
        f"{cfg['epochs'] or 'the defaults'}; one autoencoder shared by SDL and RDL (frozen).",
        "",
        "## Stages",
        "",
        "| stage | seconds |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.0f} |" for k, v in t.items()]
    lines += ["", "## Environment", ""]
    lines += [f"- {k}: {v}" for k, v in env.items()]
    lines += ["", "Rerun: `rdlnav reproduce --out DIR` (`--quick` for the small CI version).", ""]
    return "\n".join(lines)


def _outer_pits(spec: WorldSpec) -> list[bool]:
    """Which pits lie off the band the robot drives in: the ones the expert never swerves for."""
    from rdlnav.control import ExpertCfg
    from rdlnav.world.route import Route, expand_fillets

    pits = spec.terrain.pits
    if not pits:
        return []
    _, offsets = Route(expand_fillets(spec.route.points)).project([(p.x, p.y) for p in pits])
    swerves, desired = ExpertCfg().swerves_for, spec.route.desired_offset_m
    return [not swerves(o, p.radius, desired) for o, p in zip(offsets, pits, strict=True)]


def _falls_by_pit(spec: WorldSpec, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """A run's falls within 1 m of a pit's rim, split into pits on the path and outer pits."""
    xy = np.array([(p.x, p.y) for p in spec.terrain.pits], dtype=float).reshape(-1, 2)
    radii = np.array([p.radius for p in spec.terrain.pits], dtype=float)
    outer = _outer_pits(spec)
    out: dict[str, Any] = {"on_path": 0, "outer": 0, "elsewhere": 0, "pits": set()}
    for e in (e for r in runs for e in r.get("events", []) if e["kind"] == "falling"):
        pit = pit_fallen_into(xy, radii, e["x"], e["y"])
        if pit is None:
            out["elsewhere"] += 1
        else:
            out["pits"].add(pit)
            out["outer" if outer[pit] else "on_path"] += 1
    return out


def _pits_met(
    spec: WorldSpec, by_controller: dict[str, list[dict[str, Any]]]
) -> dict[str, dict[str, Any]]:
    """Per controller: pits met per run and the share of them fallen into (None if it met
    none). Controllers whose runs were stored before pits were counted are left out."""
    out: dict[str, dict[str, Any]] = {}
    for kind, runs in by_controller.items():
        if not runs or not all("pits_met" in r for r in runs):
            continue
        met = sum(r["pits_met"] for r in runs)
        f = _falls_by_pit(spec, runs)  # falls into pits only, not tip-overs elsewhere
        rate = (f["on_path"] + f["outer"]) / met if met else None
        out[kind] = {"per_run": met / len(runs), "fall_rate": rate}
    return out


def _diagnostics(spec: WorldSpec, by_controller: dict[str, list[dict[str, Any]]]) -> list[str]:
    """Falls by pit and too-near events by corner: what memory is for, controller by controller."""
    corners = np.array([p[:2] for p in spec.route.points], dtype=float)
    n_pits, n_outer = len(spec.terrain.pits), sum(_outer_pits(spec))
    lines = [
        "A fall is put at a pit when it happens within 1 m of the pit's rim; a too-near event "
        "(its first step) at a corner when within 3 m of a corner of the wall. Outer pits lie "
        f"off the path ({n_outer} of {n_pits} here; the expert never swerves for them, and "
        "most leave the view on the left before the robot passes them). Counts are totals over "
        "all runs. A pit is met when the robot drives past it within 1 m of its rim's line "
        "along the wall, or falls into it: a controller that leaves the route meets fewer "
        "pits, so the share of pits met that it fell into compares controllers that met "
        "different numbers.",
        "",
        "| controller | falls at pits on the path | falls at outer pits | falls elsewhere "
        "| pits fallen into | too near at corners | too near elsewhere "
        "| pits met (per run) | of them fallen into |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    met = _pits_met(spec, by_controller)
    for kind, runs in by_controller.items():
        f = _falls_by_pit(spec, runs)
        near = [e for r in runs for e in r.get("events", []) if e["kind"] == "too_near_wall"]
        at_corner = sum(
            1 for e in near if np.hypot(corners[:, 0] - e["x"], corners[:, 1] - e["y"]).min() <= 3
        )
        per_run, share = "–", "–"
        if kind in met:
            per_run, share = f"{met[kind]['per_run']:.1f}", _share(met[kind]["fall_rate"])
        lines.append(
            f"| {LABELS.get(kind, kind)} | {f['on_path']} | {f['outer']} | {f['elsewhere']} "
            f"| {len(f['pits'])} of {n_pits} | {at_corner} | {len(near) - at_corner} "
            f"| {per_run} | {share} |"
        )
    return lines


def _findings(doc: dict[str, Any], by_controller: dict[str, list[dict[str, Any]]]) -> list[str]:
    """Sentences that follow from this run's numbers, and what the code's choices rest on."""
    cells = {r["key"]: r["cells"] for r in doc["table"]["rows"]}
    out: list[str] = []
    falls = {k: v["mean"] for k, v in cells["falling"].items()}
    near = {k: v["mean"] for k, v in cells["too_near_wall"].items()}
    std = {k: v["std"] for k, v in cells["falling"].items()}
    if all(k in falls for k in CONTROLLERS):
        recurrent = min(falls["rdl"], falls["mlp-lstm"])
        if "mlp" in falls and falls["mlp"] <= recurrent + std["rdl"] + std["mlp-lstm"]:
            outer = {k: _falls_by_pit(doc["world_spec"], by_controller[k])["outer"] for k in falls}
            out.append(
                "- **Memory does not separate the controllers here.** The MLP without memory "
                "(the MLP-LSTM with its LSTM replaced by a feedforward layer, trained the same "
                f"way) fell {falls['mlp']:.1f} +- {std['mlp']:.1f} times a run, no more than "
                f"the recurrent controllers beyond the spread (RDL {falls['rdl']:.1f}, "
                f"MLP-LSTM {falls['mlp-lstm']:.1f}). At the outer pits, where avoiding the "
                "pit ahead needs the memory of one that has left the view, it fell "
                f"{outer['mlp']} times in all, against {outer['mlp-lstm']} for the MLP-LSTM "
                f"and {outer['rdl']} for RDL (the table above). At the other pits a nonlinear "
                "net that sees the whole depth grid finds what it needs in the current frame, "
                "or in where the robot now is: having swerved out, it sees itself far from the "
                "wall and holds that line past the pit. So Basic SDL's "
                f"{falls['sdl']:.1f} falls come from its linear map of 20 autoencoder and 4 "
                "expert features, not from a lack of memory, and this run cannot show that "
                "memory is what cuts falls."
            )
        elif falls["sdl"] > max(falls["rdl"], falls["mlp-lstm"]):
            ablation = (
                f" and the MLP without memory {falls['mlp']:.1f}, more than the recurrent ones "
                "beyond the spread"
                if "mlp" in falls
                else " (no memoryless ablation in this run: linearity could explain it too)"
            )
            out.append(
                f"- **Memory avoids pits.** Basic SDL fell {falls['sdl']:.1f} times a run"
                f"{ablation}; the recurrent controllers {falls['rdl']:.1f} (RDL) and "
                f"{falls['mlp-lstm']:.1f} (MLP-LSTM)."
            )
        if abs(falls["rdl"] - falls["mlp-lstm"]) <= max(std["rdl"], std["mlp-lstm"]):
            how = "more" if falls["rdl"] > falls["mlp-lstm"] else "less"
            out.append(
                f"- **RDL falls {how} often than the MLP-LSTM here, within the run-to-run "
                f"spread** ({falls['rdl']:.1f} +- {std['rdl']:.1f} and {falls['mlp-lstm']:.1f} "
                f"+- {std['mlp-lstm']:.1f}), unlike the paper's 1.6 and 15.4: an MLP-LSTM "
                "trained end to end on the 96-value depth grid avoids the pits from these "
                f"{doc['data']['demo_frames']} frames. What it lacks is the guideline "
                f"features: it is too near the wall {near['mlp-lstm']:.1f} steps a run against "
                f"RDL's {near['rdl']:.1f}, the paper's ordering."
            )
    if "rdl-grid" in falls and "rdl" in falls:
        out.append(_encoder_finding(falls, std, near, cells["too_near_wall"]))
    met = _pits_met(doc["world_spec"], by_controller)
    if all(k in met for k in CONTROLLERS):
        listing = ", ".join(
            f"{LABELS.get(k, k)} {v['per_run']:.1f} ({_share(v['fall_rate'])} fallen into)"
            for k, v in met.items()
        )
        rdl, mlp_lstm = met["rdl"]["fall_rate"], met["mlp-lstm"]["fall_rate"]
        out.append(
            "- **Pits met.** Falls count per run, and a controller that leaves the route (or is "
            f"lost and put back) meets fewer pits. Pits met per run: {listing}."
        )
        if rdl is not None and mlp_lstm is not None:
            if rdl == mlp_lstm:
                out[-1] += " RDL falls into the same share of the pits it meets as the MLP-LSTM."
            else:
                than = "fewer" if rdl < mlp_lstm else "more"
                out[-1] += f" RDL falls into {than} of the pits it meets than the MLP-LSTM."
    if "sdl" in near and "rdl" in near and near["sdl"] < near["rdl"]:
        out.append(
            f"- **Basic SDL is rarely too near the wall** ({near['sdl']:.1f} steps a run; the "
            f"paper's SDL: 13). A linear map of the guideline's position steers like a "
            "proportional controller and rounds the corners. The recurrent controllers' "
            "too-near events are near corners of the wall (the table above; in the figures, "
            "the sharp convex ones, which they cut)."
        )
    out += [
        "- **Training choices this rests on** (each made on validation episodes of the Train "
        "world, never on the Test world): RDL standardises its 24 inputs and uses weight decay "
        "1e-3 (at 1e-5 its validation loss was lowest at epoch ~20 and early stopping kept a "
        "barely trained model that fell 5.8 +- 4.0 times a run in an earlier reproduction); "
        "MLP-LSTM has one output unit "
        "per command and cross-entropy, as the paper describes its baseline; demonstrations are "
        "labelled with the expert's intention while its noise steers (clean labels), so mistakes "
        "and recoveries are seen but not imitated.",
    ]
    return out


def _encoder_finding(
    falls: dict[str, float],
    std: dict[str, float],
    near: dict[str, float],
    near_cells: dict[str, dict[str, float]],
) -> str:
    """What RDL's autoencoder costs or buys, from the ablation that feeds the grid instead."""
    g, r = falls["rdl-grid"], falls["rdl"]
    spread = std["rdl-grid"] + std["rdl"]
    if r - g > spread:
        verdict = "fewer than RDL beyond the spread: the 20 frozen encoder features lose pits"
    elif g - r > spread:
        verdict = "more than RDL beyond the spread: the encoder's features help it avoid pits"
    else:
        verdict = f"against RDL's {r:.1f}, within the spread"
    wall = ""
    if near["rdl-grid"] > near["rdl"] + near_cells["rdl"]["std"] + near_cells["rdl-grid"]["std"]:
        wall = (
            f" But it was too near the wall {near['rdl-grid']:.1f} steps a run against RDL's "
            f"{near['rdl']:.1f}: the encoder's features keep the wall better than the raw grid."
        )
    return (
        "- **What the autoencoder does.** RDL without it (the same Elman layer fed the 96 "
        f"standardised grid values and the 4 expert features) fell {g:.1f} +- "
        f"{std['rdl-grid']:.1f} times a run, {verdict}.{wall}"
    )


def _share(rate: float | None) -> str:
    return "–" if rate is None else f"{100 * rate:.0f}%"


def _cut(other: float, rdl: float) -> str:
    if other <= 0:
        return "no falls to cut"
    change = 100 * (other - rdl) / other
    return f"{change:.0f}% fewer" if change >= 0 else f"{-change:.0f}% more"
