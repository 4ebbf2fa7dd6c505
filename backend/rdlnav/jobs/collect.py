"""A collect job: the expert drives headless at full simulation speed and every step is
recorded, as `rdlnav collect --driver expert` does; cancel keeps what was recorded."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, Literal

from sqlalchemy import Engine
from sqlmodel import Session, col, select

from rdlnav.data import Episode, Recorder
from rdlnav.learning import Cancelled
from rdlnav.learning.guardrails import PAPER_FRAMES
from rdlnav.learning.progress import StopCheck

__all__ = ["CollectCfg", "CollectStopped", "run_collect"]

Label = Literal["applied", "clean"]
OnFrames = Callable[[int, int], None]  # frames recorded so far, of how many
_REPORT_EVERY_S = 0.5


@dataclass(frozen=True, kw_only=True)
class CollectCfg:
    """Demonstrations with recoveries: the noisy expert drives, the labels are its intention."""

    frames: int = PAPER_FRAMES  # the size of the paper's data set
    noise: float = 0.5  # late reactions, short drifts and the recoveries that follow
    world: str = "train"
    tag: str = "demo"
    label: Label = "clean"  # the clean expert's intention; "applied": the command, noise included
    episode_frames: int = 470  # one episode per this many frames, each from the next start pose
    seed: int = 0
    start: int = 0

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> CollectCfg:
        """A config from a job's parameters; missing or None values keep their defaults."""
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in params.items() if k in known and v is not None})

    def as_dict(self) -> dict[str, Any]:
        """The JSON form (the page's defaults)."""
        return asdict(self)


class CollectStopped(Cancelled):
    """A collect job was cancelled; what it had recorded is kept, and listed here."""

    def __init__(self, outcome: tuple[dict[str, Any], dict[str, Any]]) -> None:
        super().__init__("cancelled by the user")
        self.outcome = outcome


def _outcome(
    engine: Engine, ids: list[int], t0: float, selector: str
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The job's metrics and result: the episodes recorded, with their frames and status."""
    with Session(engine) as s:
        rows = s.exec(select(Episode).where(col(Episode.id).in_(ids)).order_by(Episode.id)).all()
        episodes = [{"id": e.id, "frames": e.frames, "status": e.status} for e in rows]
    frames = sum(e["frames"] for e in episodes)
    wall_s = time.perf_counter() - t0
    metrics = {
        "frames": frames,
        "episodes": len(episodes),
        "wall_s": round(wall_s, 1),
        "frames_per_s": round(frames / wall_s, 1) if wall_s > 0 else None,
    }
    return metrics, {"episodes": episodes, "selector": selector}


def run_collect(
    cfg: CollectCfg,
    *,
    engine: Engine,
    world_path: str | Path,
    models_dir: Path,
    on_frames: OnFrames,
    should_stop: StopCheck,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Drive and record `cfg.frames` frames; the job's metrics and its result: the episodes
    and the selector that picks them for training. On cancel, CollectStopped carries them,
    every episode closed (the last one as interrupted)."""
    from rdlnav.collect import drive_episodes
    from rdlnav.learning.drivers import make_controller
    from rdlnav.world import load_world

    world = load_world(world_path)
    recorder, ids = Recorder(engine), []
    selector = ",".join([f"world={world.spec.name}", *(f"tag={t}" for t in _tags(cfg))])
    on_frames(0, cfg.frames)
    t0 = time.perf_counter()
    last = [t0]

    def on_step(done: int) -> None:
        if recorder.episode_id is not None and (not ids or ids[-1] != recorder.episode_id):
            ids.append(recorder.episode_id)
        now = time.perf_counter()
        if now - last[0] >= _REPORT_EVERY_S or done == cfg.frames:
            last[0] = now
            on_frames(done, cfg.frames)
            if should_stop():
                raise Cancelled

    try:
        drive_episodes(
            world,
            lambda k: make_controller(
                "expert", world, models_dir=models_dir, seed=cfg.seed + k, noise=cfg.noise
            ),
            steps=cfg.frames,
            episode_steps=cfg.episode_frames,
            start=cfg.start,
            recorder=recorder,
            episode_info={"world": world.spec.name, "driver": "expert", "tags": _tags(cfg)},
            clean_labels=cfg.label == "clean",
            on_step=on_step,
        )
    except Cancelled:
        raise CollectStopped(_outcome(engine, ids, t0, selector)) from None
    return _outcome(engine, ids, t0, selector)


def _tags(cfg: CollectCfg) -> list[str]:
    return [cfg.tag] if cfg.tag else []
