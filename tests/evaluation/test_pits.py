"""Pits met: passing close by and falling in count; a fall counts once."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import write_world


def test_pits_met_counts_passing_close_by_and_falling_in(tmp_path: Path) -> None:
    from rdlnav.evaluation.pits import PitEncounters
    from rdlnav.evaluation.run import RunSpec, run_one
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    # Pits 2 m out from the top wall, which the expert passes at ~0.95 m: one in the first
    # step from the start pose (s = 1.0, x = -3), one further on; and one far off.
    beside = ", ".join(
        f"{{x = {x}, y = {y}, radius = 0.4, depth = 0.7}}"
        for x, y in ((-2.95, 6.0), (0.0, 6.0), (6.5, 6.5))
    )
    world = write_world(tmp_path, f"pits = [{beside}]")
    r = run_one(RunSpec(model="expert", world=str(world), index=0, start=0, seed=0, steps=40))
    assert r["failures"]["falling"] == 0 and r["pits_met"] == 2

    # Straight into a pit on the path: the fall is a meeting, once, not again past the rim.
    ahead = "pits = [{x = 0.2, y = 4.95, radius = 0.8, depth = 0.7}]"
    w = load_world(write_world(tmp_path, ahead))
    sim, pits = Simulation(w), PitEncounters(w)
    obs = sim.reset(0)
    falls = 0
    for _ in range(30):
        was_falling = obs.failures.falling
        obs = sim.step(0.0)
        falls += obs.failures.falling and not was_falling
        pits.update(obs, fell=obs.failures.falling and not was_falling)
    sim.close()
    assert falls >= 1 and pits.met == falls
