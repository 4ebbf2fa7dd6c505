"""Export episodes with their effective labels (excluded frames dropped), for other tools.

`lerobot`: a LeRobot v3.0 dataset (`export/lerobot.py` documents the layout). `hdf5`: a
robomimic dataset, `dataset.hdf5` (`export/robomimic.py`).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from sqlalchemy import Engine

from rdlnav.data.export.frames import (
    ExportEpisode,
    ExportError,
    check_episodes,
    fps_of,
    read_episodes,
)
from rdlnav.data.export.lerobot import write_lerobot
from rdlnav.data.export.robomimic import write_robomimic
from rdlnav.data.tables import Episode

__all__ = ["ExportError", "ExportFormat", "ExportResult", "export_episodes"]

ExportFormat = Literal["lerobot", "hdf5"]


@dataclass(frozen=True, kw_only=True)
class ExportResult:
    """What an export wrote."""

    path: str
    format: str
    episodes: int
    frames: int


def export_episodes(
    engine: Engine,
    *,
    episode_ids: list[int],
    fmt: ExportFormat,
    out: Path,
    on_episode: Callable[[int, int], None] | None = None,
) -> ExportResult:
    """Write the episodes in `fmt` under `out` (a new or empty folder); returns the counts.

    `on_episode(done, total)` is called after each selected episode has been read and
    written. An export that fails leaves `out` as it found it.
    """
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out} is not empty; choose a new --out folder")
    existed = out.exists()
    episodes = check_episodes(engine, episode_ids)
    exported = _counted(engine, episodes, on_episode)
    try:
        if fmt == "lerobot":
            n, frames = write_lerobot(exported, out, fps=fps_of(episodes))
        else:
            n, frames = write_robomimic(exported, out)
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)
        if existed:
            out.mkdir()
        raise
    return ExportResult(path=str(out), format=fmt, episodes=n, frames=frames)


def _counted(
    engine: Engine, episodes: list[Episode], on_episode: Callable[[int, int], None] | None
) -> Iterator[ExportEpisode]:
    """The episodes' kept frames, one episode at a time; `on_episode(done, total)` after each
    selected episode is written (one with every frame excluded counts too)."""
    for done, ep in enumerate(episodes, start=1):
        yield from read_episodes(engine, [ep])
        if on_episode is not None:
            on_episode(done, len(episodes))
