"""Trajectory figures in the manner of the paper's Fig. 8: route, pits, holes, paths, failures."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only, never a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from rdlnav.world.route import Route, expand_fillets, offset_curve  # noqa: E402
from rdlnav.world.spec import WorldSpec  # noqa: E402

__all__ = ["draw_trajectories"]

_MARKERS = {
    "falling": {"marker": "X", "color": "#d62728", "s": 70, "label": "fall"},
    "lost_trajectory": {"marker": "o", "color": "#ff7f0e", "s": 55, "label": "lost trajectory"},
    "too_near_wall": {"marker": "^", "color": "#9467bd", "s": 22, "label": "too near to wall"},
}
_JUMP_M = 1.0  # consecutive path points farther apart than this: the supervisor reset the robot


def _segments(path: np.ndarray) -> list[np.ndarray]:
    """The path cut where it jumps (a reset)."""
    if len(path) < 2:
        return [path]
    gaps = np.hypot(*np.diff(path, axis=0).T) > _JUMP_M
    return np.split(path, np.nonzero(gaps)[0] + 1)


def draw_trajectories(
    spec: WorldSpec, runs: Sequence[dict[str, Any]], out: Path, *, title: str
) -> Path:
    """Write a PNG of the world's layout with every run's path and failure markers."""
    fig, ax = plt.subplots(figsize=(9, 6.5), dpi=110)
    _draw_layout(ax, spec)
    _draw_paths(ax, runs)
    _draw_events(ax, runs)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.25)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def _draw_layout(ax: Axes, spec: WorldSpec) -> None:
    """The wall, the guideline, the pits and the holes."""
    route = Route(expand_fillets(spec.route.points))
    wall = np.vstack([route.vertices, route.vertices[:1]])
    ax.plot(wall[:, 0], wall[:, 1], color="#555555", lw=2.5, label="wall", zorder=2)
    line = offset_curve(route, spec.guideline.offset_m)
    line = np.vstack([line, line[:1]])
    ax.plot(line[:, 0], line[:, 1], color="#e6b800", lw=1, ls="--", label="guideline", zorder=2)
    for i, pit in enumerate(spec.terrain.pits):
        ax.add_patch(
            Circle(
                (pit.x, pit.y),
                pit.radius,
                color="#222222",
                alpha=0.85,
                zorder=3,
                label="pit" if i == 0 else None,
            )
        )
    for i, hole in enumerate(spec.terrain.holes):
        ax.add_patch(
            Circle(
                (hole.x, hole.y),
                hole.radius,
                fill=False,
                color="#8c564b",
                lw=1,
                zorder=3,
                label="hole" if i == 0 else None,
            )
        )


def _draw_paths(ax: Axes, runs: Sequence[dict[str, Any]]) -> None:
    """Each run's path in a colour of its own, broken where the robot was put back."""
    colors = plt.cm.tab10(np.linspace(0, 1, 10))
    for k, run in enumerate(runs):
        path = np.asarray(run.get("path") or [], dtype=float).reshape(-1, 2)
        for j, seg in enumerate(_segments(path)):
            ax.plot(
                seg[:, 0],
                seg[:, 1],
                color=colors[k % 10],
                lw=1.1,
                alpha=0.9,
                zorder=4,
                label=f"run {run.get('run', k)}" if j == 0 else None,
            )


def _events(n: int) -> str:
    """`1 event`, `3 events`: what a legend entry counts (a too-near event spans many steps)."""
    return f"{n} event" if n == 1 else f"{n} events"


def _draw_events(ax: Axes, runs: Sequence[dict[str, Any]]) -> None:
    """A marker where each fall, lost trajectory and too-near event began."""
    for key, style in _MARKERS.items():
        pts = [(e["x"], e["y"]) for r in runs for e in r.get("events", []) if e["kind"] == key]
        if pts:
            xy = np.asarray(pts)
            ax.scatter(
                xy[:, 0],
                xy[:, 1],
                zorder=5,
                edgecolors="black",
                linewidths=0.4,
                **{**style, "label": f"{style['label']} ({_events(len(pts))})"},
            )
