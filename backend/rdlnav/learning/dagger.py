"""Learning from takeovers (DAgger), headless.

Round r (1..K): the current model drives the Train world (or, given more drive worlds, the
r-th of them in turn) for `frames_per_round` steps, in episodes of `episode_steps` from the
drive start poses, while the noiseless expert watches.
- mode "gated" (gated DAgger, as a person taking over on the drive page): the takeover gate
  (control/takeover.py) lets the expert drive where the model is about to fail; each takeover
  is recorded as its own episode, labelled with the expert's commands;
- mode "all" (plain DAgger): the model drives every step and every visited frame is recorded
  with the expert's command as its label.
Then the model is retrained (same kind, seed, output mode and frozen autoencoder) on the
demonstrations plus every episode the loop has recorded so far, and evaluated alone, without
the gate, from the validation start poses of the validation worlds (default: the Train world
alone). Round 0 is the model the loop starts from, evaluated the same way. Nothing here looks
at the Test world.

Loops tag their episodes "dagger:<run>", so loops writing to the same database never train
on each other's data. They may share one SQLite file: it runs in WAL mode with a busy timeout,
and each loop writes one short transaction per episode (PostgreSQL needs nothing more).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from sqlalchemy import Engine

from rdlnav.control import TakeoverCfg
from rdlnav.data import Recorder, make_engine
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.dagger_drive import VAL_KEYS, drive_watched, validate
from rdlnav.learning.dataset import EpisodeSelector, parse_selector, select_episode_ids
from rdlnav.learning.guardrails import PAPER_FRAMES
from rdlnav.learning.kinds import ControllerKind
from rdlnav.learning.progress import StopCheck, never
from rdlnav.learning.registry import ModelRecord, load_record

__all__ = [
    "MAX_EXTRA_FRAMES",
    "OUT_OF_BAND_WEIGHT",
    "DaggerCfg",
    "chosen_round",
    "run_dagger",
    "val_score",
]

Mode = Literal["gated", "all"]
Log = Callable[[str], None]
OnRound = Callable[[dict[str, Any]], None]
MAX_EXTRA_FRAMES = PAPER_FRAMES // 2  # the budget: at most half the demonstrations again
# How rounds are compared on validation: a fall or a lost trajectory counts 1, and driving
# outside the wall band (too near or too far) for a tenth of the validation steps counts 1.
OUT_OF_BAND_WEIGHT = 10.0


@dataclass(frozen=True, kw_only=True)
class DaggerCfg:
    """One DAgger loop. The defaults drive 3 x 940 = 2,820 steps: half the paper's 5,640
    demonstrations, the most that mode "all" may add."""

    controller: ControllerKind
    rounds: int = 3
    frames_per_round: int = 940
    mode: Mode = "gated"
    seed: int = 0
    world: str = "train"
    # Drive worlds beyond `world`: round r drives (world, *more_worlds)[(r - 1) % n].
    more_worlds: tuple[str, ...] = ()
    # The worlds every round is validated on, each from every val start pose; () is `world`.
    val_worlds: tuple[str, ...] = ()
    episode_steps: int = 470
    epochs: int | None = None  # None: the controller's own default (nets.py)
    drive_starts: tuple[int, ...] = (0, 2, 4, 6)
    val_starts: tuple[int, ...] = (1, 3, 5)
    val_steps: int = 1800
    run: str | None = None  # the loop's tag is "dagger:<run>"; None: kind-mode-s<seed>
    takeover: TakeoverCfg = field(default_factory=TakeoverCfg)

    @property
    def drive_worlds(self) -> tuple[str, ...]:
        """The worlds the rounds drive in turn: `world`, then `more_worlds`."""
        return (self.world, *self.more_worlds)

    @property
    def run_tag(self) -> str:
        """The tag on every episode this loop records."""
        return f"dagger:{self.run or f'{self.controller}-{self.mode}-s{self.seed}'}"

    def starts(self, round_: int) -> list[int]:
        """Round r's drive start poses: the list turned by seed and round, so rounds and seeds
        begin in different places."""
        n = len(self.drive_starts)
        shift = (self.seed + round_ - 1) % n
        return list(self.drive_starts[shift:] + self.drive_starts[:shift])

    def as_dict(self) -> dict[str, Any]:
        """The JSON form (a job's parameters, the CLI's --json)."""
        return asdict(self) | {"run_tag": self.run_tag}


def run_dagger(
    cfg: DaggerCfg,
    *,
    db: Path | str,
    models_dir: Path,
    worlds_dir: Path,
    base_model: str | None = None,
    demos: str = "tag=demo",
    log: Log | None = None,
    on_round: OnRound | None = None,
    should_stop: StopCheck = never,
) -> list[dict[str, Any]]:
    """Run the loop; one dict per round, round 0 the starting model (`base_model`, else one
    trained on `demos`). `db` is a SQLite file or a database URL."""
    from rdlnav.world import load_world

    _check(cfg)
    say = log or (lambda _m: None)
    engine = make_engine(db)
    try:
        drive_worlds = [load_world(w, worlds_dir=worlds_dir) for w in cfg.drive_worlds]
        val_worlds = [load_world(w, worlds_dir=worlds_dir) for w in cfg.val_worlds or (cfg.world,)]
        names = [w.spec.name for w in val_worlds]
        if len(set(names)) < len(names):  # its runs would count twice
            from rdlnav.world import WorldFileError

            raise WorldFileError(f"val_worlds: a world is named twice: {', '.join(names)}")
        demo_ids = select_episode_ids(engine, parse_selector(demos))
        if not demo_ids:
            from rdlnav.learning.guardrails import NoEpisodes

            raise NoEpisodes(demos, field="demos")
        t0 = time.perf_counter()
        record = _start_model(cfg, engine, models_dir, base_model, demos, say)
        loop = _Loop(
            cfg=cfg,
            drive_worlds=drive_worlds,
            val_worlds=val_worlds,
            engine=engine,
            models_dir=models_dir,
            demo_ids=demo_ids,
            train_cfg=_retrain_cfg(cfg, record),
            should_stop=should_stop,
            say=say,
        )
        rounds = [_round_zero(loop, record, time.perf_counter() - t0)]
        _emit(rounds[-1], say, on_round)
        for r in range(1, cfg.rounds + 1):
            record, row = loop.round(r, record)
            rounds.append(row)
            _emit(row, say, on_round)
    finally:
        engine.dispose()
    return rounds


@dataclass(kw_only=True)
class _Loop:
    """What the rounds of one loop share, and what they have recorded so far."""

    cfg: DaggerCfg
    drive_worlds: list[Any]
    val_worlds: list[Any]
    engine: Engine
    models_dir: Path
    demo_ids: list[int]
    train_cfg: TrainCfg
    should_stop: StopCheck
    say: Log
    recorded: list[int] = field(default_factory=list)
    frames_added: int = 0

    def round(self, r: int, record: ModelRecord) -> tuple[ModelRecord, dict[str, Any]]:
        """Round r from the model `record`: drive watched, retrain, validate; the new model
        and the round's row."""
        from rdlnav.learning.training import train

        cfg, t0 = self.cfg, time.perf_counter()
        world = self.drive_worlds[(r - 1) % len(self.drive_worlds)]
        self.say(
            f"round {r}: {record.id} drives {cfg.frames_per_round} steps on "
            f"{world.spec.name} ({cfg.mode})"
        )
        drive = drive_watched(
            world,
            lambda: _controller(record),
            recorder=Recorder(self.engine),
            steps=cfg.frames_per_round,
            episode_steps=cfg.episode_steps,
            starts=cfg.starts(r),
            mode=cfg.mode,
            model_name=f"model:{record.id}",
            run_tag=cfg.run_tag,
            takeover=cfg.takeover,
            should_stop=self.should_stop,
        )
        self.recorded += drive.episode_ids
        self.frames_added += drive.frames
        episodes = EpisodeSelector(ids=_ranges(self.demo_ids + self.recorded)).as_text()
        self.say(f"round {r}: {drive.frames} frames added; retraining on {episodes}")
        new = train(
            replace(self.train_cfg, episodes=episodes),
            engine=self.engine,
            models_dir=self.models_dir,
            should_stop=self.should_stop,
        )
        val = self.validate(new)
        row = _row(cfg, r, new, drive, self.frames_added) | {"world": world.spec.name, "val": val}
        row["val_score"] = round(val_score(val), 4)
        row["wall_s"] = round(time.perf_counter() - t0, 1)
        return new, row

    def validate(self, record: ModelRecord) -> dict[str, Any]:
        """The model alone, without the gate, from the validation start poses of each
        validation world: every run (with its world's name) and the totals over all."""
        parts = [
            validate(
                world,
                lambda: _controller(record),
                starts=list(self.cfg.val_starts),
                steps=self.cfg.val_steps,
                should_stop=self.should_stop,
            )
            for world in self.val_worlds
        ]
        runs = [
            {"world": world.spec.name} | run
            for world, part in zip(self.val_worlds, parts, strict=True)
            for run in part["runs"]
        ]
        totals = {k: sum(part[k] for part in parts) for k in VAL_KEYS}
        return {"runs": runs, "steps": self.cfg.val_steps, **totals}


def _check(cfg: DaggerCfg) -> None:
    """ValueError naming a value the loop cannot run with."""
    if cfg.rounds < 1 or cfg.frames_per_round < 1 or cfg.episode_steps < 1:
        raise ValueError("rounds, frames_per_round and episode_steps must be at least 1")
    if not cfg.drive_starts or not cfg.val_starts or cfg.val_steps < 1:
        raise ValueError("drive_starts and val_starts need a start pose, val_steps a step")


def _controller(record: ModelRecord) -> Any:
    """A fresh driver for the model (its memory empty)."""
    from rdlnav.learning.controller import LearnedController

    return LearnedController(record)


def _start_model(
    cfg: DaggerCfg, engine: Any, models_dir: Path, base: str | None, demos: str, say: Log
) -> ModelRecord:
    """The model round 1 drives: `base` if given (of the loop's kind), else one trained now."""
    if base is not None:
        record = load_record(base, models_dir)
        if record.kind != cfg.controller:
            from rdlnav.learning.registry import ModelError

            raise ModelError(f"base model {record.id} is a {record.kind}, not {cfg.controller}")
        return record
    from rdlnav.learning.training import train

    say(f"round 0: training {cfg.controller} seed {cfg.seed} on {demos}")
    params = {"controller": cfg.controller, "seed": cfg.seed, "episodes": demos}
    cfg_0 = TrainCfg.from_params(params | {"epochs": cfg.epochs})
    return train(cfg_0, engine=engine, models_dir=models_dir)


def _retrain_cfg(cfg: DaggerCfg, record: ModelRecord) -> TrainCfg:
    """Retraining keeps the starting model's kind, seed, output mode and frozen autoencoder."""
    params = {
        "controller": cfg.controller,
        "seed": cfg.seed,
        "autoencoder_id": record.autoencoder_id,
        "output_mode": record.config.get("output_mode"),
        "epochs": cfg.epochs,
    }
    return TrainCfg.from_params(params)


def _round_zero(loop: _Loop, record: ModelRecord, wall_s: float) -> dict[str, Any]:
    """Round 0's row: the starting model, validated as every round's is."""
    t0 = time.perf_counter()
    row = {
        "round": 0,
        "model_id": record.id,
        "world": None,
        "frames_added": 0,
        "frames_total_added": 0,
        "episodes_added": 0,
        "driven_steps": 0,
        "expert_steps": 0,
        "takeovers": 0,
        "takeover_share": None,
        "reasons": {},
        "val_mse": record.metrics.get("val_mse"),
        "val": loop.validate(record),
    }
    row["val_score"] = round(val_score(row["val"]), 4)
    row["wall_s"] = round(wall_s + time.perf_counter() - t0, 1)
    return row


def _row(cfg: DaggerCfg, r: int, record: ModelRecord, drive: Any, total: int) -> dict:
    """Round r's row, less its validation and time: what its drive added, its model."""
    share = drive.expert_steps / drive.steps if drive.steps else 0.0
    return {
        "round": r,
        "model_id": record.id,
        "frames_added": drive.frames,
        "episodes_added": len(drive.episode_ids),
        "frames_total_added": total,
        "driven_steps": drive.steps,
        "expert_steps": drive.expert_steps,
        "takeovers": drive.takeovers,
        "takeover_share": round(share, 4) if cfg.mode == "gated" else None,
        "reasons": dict(sorted(drive.reasons.items())),
        "val_mse": record.metrics.get("val_mse"),
    }


def _emit(row: dict[str, Any], say: Log, on_round: OnRound | None) -> None:
    """Log a finished round's line and hand its row to `on_round`."""
    say(summary_line(row))
    if on_round is not None:
        on_round(row)


def summary_line(row: dict[str, Any]) -> str:
    """One line of a round: what it added and how its model drove on validation."""
    v = row["val"]
    share = row["takeover_share"]
    took = f", takeover share {100 * share:.1f}%" if share is not None else ""
    return (
        f"round {row['round']}: {row['model_id']}: +{row['frames_added']} frames"
        f" ({row['driven_steps']} steps driven{took}); validation: falls {v['falling']}, "
        f"too near {v['too_near_wall']}, lost {v['lost_trajectory']}, too far "
        f"{v['too_far_wall']} in {len(v['runs'])} x {v['steps']} steps (score "
        f"{val_score(v):.2f}); {row['wall_s']:.0f} s"
    )


def val_score(val: dict[str, Any]) -> float:
    """A round's validation as one number, lower is better: falls + lost trajectories +
    OUT_OF_BAND_WEIGHT x the share of validation steps too near or too far from the wall."""
    steps = val["steps"] * max(1, len(val["runs"]))
    out_of_band = (val["too_near_wall"] + val["too_far_wall"]) / steps
    return val["falling"] + val["lost_trajectory"] + OUT_OF_BAND_WEIGHT * out_of_band


def chosen_round(rounds: list[dict[str, Any]]) -> int:
    """The loop's result: the round (1..K) whose model validated best (`val_score` over the
    validation worlds, the Train world by default), the earliest of equals; the rounds' own
    models, not the Test world's runs, decide. A loop of round 0 alone has no DAgger model: 0."""
    later = [r for r in rounds if r["round"] >= 1]
    if not later:
        return 0
    return min(later, key=lambda r: (val_score(r["val"]), r["round"]))["round"]


def _ranges(ids: list[int]) -> tuple[tuple[int, int], ...]:
    """Sorted ids as inclusive (first, last) runs."""
    out: list[list[int]] = []
    for i in sorted(set(ids)):
        if out and i == out[-1][1] + 1:
            out[-1][1] = i
        else:
            out.append([i, i])
    return tuple((lo, hi) for lo, hi in out)
