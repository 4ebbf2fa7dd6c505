"""The reproduction's first two stages: recorded drives on the Train world, then every
controller kind trained with every seed on them."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from functools import partial
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rdlnav.evaluation.executors import default_workers
from rdlnav.learning.kinds import KINDS, METHOD

if TYPE_CHECKING:
    from rdlnav.data import Recorder
    from rdlnav.learning import TrainCfg
    from rdlnav.world import BuiltWorld

__all__ = ["collect", "train_all", "train_autoencoders", "train_jobs"]

Log = Callable[[str], None]
_RANDOM_SEEDS = 1000  # the random drives' seeds start here, clear of the expert's
_RANDOM_START = 3  # and their start poses here


def collect(
    world_name: str,
    db: Path,
    *,
    worlds_dir: Path,
    demo_frames: int,
    random_frames: int,
    episode_steps: int,
    noise: float,
) -> dict[str, int]:
    """Noisy-expert demonstrations (tag demo, labelled with the expert's intention) and
    random drives (tag random) into the database `db`; their frame and episode counts."""
    from rdlnav.data import Recorder, make_engine
    from rdlnav.world import load_world

    world = load_world(world_name, worlds_dir=worlds_dir)
    engine = make_engine(db)
    recorder = Recorder(engine)
    drive = partial(_drive, world, recorder, episode_steps=episode_steps)
    demo = drive("expert", demo_frames, tag="demo", noise=noise, clean_labels=True)
    rand = drive(
        "random", random_frames, tag="random", seed_base=_RANDOM_SEEDS, start=_RANDOM_START
    )
    engine.dispose()
    return {
        "demo_frames": sum(e["frames"] for e in demo),
        "demo_episodes": len(demo),
        "random_frames": sum(e["frames"] for e in rand),
        "random_episodes": len(rand),
    }


def _drive(
    world: BuiltWorld,
    recorder: Recorder,
    driver: str,
    frames: int,
    *,
    tag: str,
    episode_steps: int,
    noise: float = 0.0,
    seed_base: int = 0,
    start: int = 0,
    clean_labels: bool = False,
) -> list[dict[str, Any]]:
    """`frames` recorded steps of `driver`, episode k from start pose `start + k` with seed
    `seed_base + k`, tagged `tag`; each episode's id and frames."""
    from rdlnav.collect import drive_episodes
    from rdlnav.learning.drivers import make_controller

    def controller(k: int) -> Any:
        return make_controller(
            driver, world, models_dir=Path(), seed=seed_base + k, noise=noise
        )  # models_dir: no model drives here

    info = {"world": world.spec.name, "operator": "rdlnav reproduce"}
    return drive_episodes(
        world,
        controller,
        steps=frames,
        episode_steps=episode_steps,
        start=start,
        recorder=recorder,
        episode_info=info | {"driver": driver, "tags": [tag]},
        clean_labels=clean_labels,
    ).episodes


def _train_one(cfg: TrainCfg, db: str, models_dir: str) -> dict[str, Any]:
    """One training run in a worker process (one torch thread: the pool is the parallelism)."""
    import torch

    from rdlnav.data import make_engine
    from rdlnav.learning import train

    torch.set_num_threads(1)
    engine = make_engine(db)
    rec = train(cfg, engine=engine, models_dir=Path(models_dir))
    engine.dispose()
    return {
        "controller": rec.kind,
        "seed": cfg.seed,
        "model_id": rec.id,
        "path": rec.path,
        "autoencoder_id": rec.autoencoder_id,
        "metrics": rec.metrics,
    }


def _train_autoencoder(cfg: TrainCfg, db: str, models_dir: str) -> dict[str, Any]:
    """A new autoencoder of the run's recipe and seed, in a worker process (one torch
    thread); its seed, id and metrics."""
    import torch

    from rdlnav.data import make_engine
    from rdlnav.learning.autoencoder_training import fit_autoencoder

    torch.set_num_threads(1)
    engine = make_engine(db)
    rec = fit_autoencoder(cfg, engine=engine, models_dir=Path(models_dir))
    engine.dispose()
    return {"seed": cfg.seed, "autoencoder_id": rec.id, "metrics": rec.metrics}


def _cfgs(
    params: Sequence[dict[str, Any]], epochs: int | None, autoencoder_epochs: int | None
) -> list[TrainCfg]:
    """The reproduction's training runs: each of `params` (controller, seed and perhaps
    autoencoder_id) on the demonstrations, continuous outputs."""
    from rdlnav.learning import TrainCfg

    base = {
        "episodes": "tag=demo",
        "autoencoder_episodes": None,  # demonstrations and random drives
        "output_mode": "continuous",
        "epochs": epochs,
        "autoencoder_epochs": autoencoder_epochs,
    }
    return [TrainCfg.from_params(base | p) for p in params]


def train_jobs(
    params: Sequence[dict[str, Any]],
    *,
    db: Path,
    models_dir: Path,
    epochs: int | None,
    workers: int | None,
    log: Log | None = None,
) -> list[dict[str, Any]]:
    """Train each of `params` (each names its autoencoder, or is a kind without one) on the
    demonstrations, `workers` at a time; results in order."""
    return _train_rest(_cfgs(params, epochs, None), workers, db, models_dir, log)


def train_autoencoders(
    seeds: Sequence[int],
    *,
    db: Path,
    models_dir: Path,
    epochs: int | None,
    workers: int | None,
) -> list[dict[str, Any]]:
    """One autoencoder per seed, each as the reproduction's first run of the method would
    train it (every episode's grids), `workers` at a time; each one's seed, id and metrics."""
    cfgs = _cfgs([{"controller": METHOD, "seed": s} for s in seeds], None, epochs)
    return _in_processes(_train_autoencoder, cfgs, workers, db, models_dir, lambda _c: None)


def train_all(
    controllers: Sequence[str],
    seeds: Sequence[int],
    *,
    db: Path,
    models_dir: Path,
    epochs: int | None,
    autoencoder_epochs: int | None,
    workers: int | None,
    log: Log,
    autoencoder_id: str | None = None,
    trained: Sequence[dict[str, Any]] = (),
) -> list[dict[str, Any]]:
    """Every controller kind with every seed on the demonstrations, sharing one autoencoder:
    `autoencoder_id`, or else one trained now on every episode. Models in `trained` (by kind
    and seed) are not trained again; sorted by kind, then seed."""
    done = {(m["controller"], m["seed"]) for m in trained}
    params = [
        {"controller": c, "seed": s}
        | ({"autoencoder_id": autoencoder_id} if autoencoder_id else {})
        for c in controllers
        for s in seeds
        if (c, s) not in done
    ]
    jobs = _cfgs(params, epochs, autoencoder_epochs)
    out: list[dict[str, Any]] = list(trained)
    # Without an autoencoder named, the first job that needs one trains it; every other one
    # reuses it (frozen).
    first = next((j for j in jobs if KINDS[j.controller].uses_encoder), None)
    if first is not None and autoencoder_id is None:
        jobs.remove(first)
        out.append(_train_one(first, str(db), str(models_dir)))
        log(f"trained {first.controller} seed {first.seed} and the autoencoder")
        jobs = [replace(j, autoencoder_id=out[-1]["autoencoder_id"]) for j in jobs]
    out += _train_rest(jobs, workers, db, models_dir, log)
    return sorted(out, key=lambda r: (list(controllers).index(r["controller"]), r["seed"]))


def _train_rest(
    jobs: list[TrainCfg], workers: int | None, db: Path, models_dir: Path, log: Log | None
) -> list[dict[str, Any]]:
    """Train each job, `workers` at a time in spawned processes; results in job order."""
    say = log or (lambda _m: None)
    return _in_processes(
        _train_one,
        jobs,
        workers,
        db,
        models_dir,
        lambda j: say(f"trained {j.controller} seed {j.seed}"),
    )


def _in_processes(
    fn: Callable[[TrainCfg, str, str], dict[str, Any]],
    cfgs: list[TrainCfg],
    workers: int | None,
    db: Path,
    models_dir: Path,
    done: Callable[[TrainCfg], None],
) -> list[dict[str, Any]]:
    """`fn(cfg, db, models_dir)` for each cfg, `workers` at a time in spawned processes (in
    this one with one worker or one cfg); results in order, `done(cfg)` after each."""
    out = []
    workers = workers or default_workers(len(cfgs))
    if workers <= 1 or len(cfgs) <= 1:
        for c in cfgs:
            out.append(fn(c, str(db), str(models_dir)))
            done(c)
        return out
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(fn, c, str(db), str(models_dir)) for c in cfgs]
        for c, fut in zip(cfgs, futures, strict=True):
            out.append(fut.result())
            done(c)
    return out
