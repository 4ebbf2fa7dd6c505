"""The trajectory figure: its legend counts failure events, as the markers show them."""

from __future__ import annotations

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from rdlnav.evaluation.figure import draw_trajectories
from rdlnav.world import load_world_spec

REPO = Path(__file__).resolve().parents[2]


def test_the_legend_says_events(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    legends: list[str] = []
    save = Figure.savefig

    def spy(fig: Figure, *args: object, **kwargs: object) -> None:
        legends.extend(t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts())
        save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", spy)
    near = {"kind": "too_near_wall", "x": 1.0, "y": 1.0}
    runs = [
        {
            "run": 0,
            "path": [[0.0, 0.0], [1.0, 1.0]],
            "events": [{"kind": "falling", "x": 0.0, "y": 0.0}, near, near | {"x": 2.0}],
        }
    ]
    spec = load_world_spec(REPO / "worlds" / "test.toml")
    out = draw_trajectories(spec, runs, tmp_path / "f.png", title="t")
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert "fall (1 event)" in legends and "too near to wall (2 events)" in legends
