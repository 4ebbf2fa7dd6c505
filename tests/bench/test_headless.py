"""The in-process benchmark figures on a tiny world: each is a positive rate."""

from __future__ import annotations

from rdlnav.bench.headless import recorder_figures, sim_figures
from rdlnav.world import BuiltWorld


def test_simulation_figures_sit_below_their_ceiling(tiny_world: BuiltWorld) -> None:
    sim = sim_figures(tiny_world, 8, name="tiny")
    assert sim["world"] == "tiny" and sim["steps"] == 8
    assert 0 < sim["control_steps_per_s"] and 0 < sim["ceiling_steps_per_s"]
    assert sim["physics_steps_per_s"] > sim["ceiling_steps_per_s"]


def test_recorder_figures_are_rates(tiny_world: BuiltWorld) -> None:
    rec = recorder_figures(tiny_world, 8)
    assert rec["recorder_frames_per_s"] > 0 and rec["raw_insert_rows_per_s"] > 0
