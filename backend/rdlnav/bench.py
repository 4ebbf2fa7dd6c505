"""Benchmarks: each figure is printed beside its ceiling (the raw cost of the same work)."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import mujoco

__all__ = ["run_benchmarks"]

REAL_TIME_GOAL = 15.0
CEILING_GOAL = 0.8


def _sim_figures(world_name: str, steps: int) -> dict:
    from rdlnav.control import ExpertController, rollout
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(world_name)
    sim = Simulation(world)
    rollout(sim, ExpertController(world), steps=5)
    t0 = time.perf_counter()
    result = rollout(sim, ExpertController(world), steps=steps, start=1)
    ours = steps / (time.perf_counter() - t0)
    # The ceiling: the same simulated time of bare mj_step, plus the camera's render alone.
    substeps = round(sim.control_period_s / sim.model.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(steps):
        for _ in range(substeps):
            mujoco.mj_step(sim.model, sim.data)
    physics_s = time.perf_counter() - t0
    sim.reset(1)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.camera.capture(sim.data)
    render_s = time.perf_counter() - t0
    sim.close()
    ceiling = steps / (physics_s + render_s)
    return {
        "world": world_name,
        "steps": result.steps,
        "control_steps_per_s": ours,
        "ceiling_steps_per_s": ceiling,
        "real_time_factor": ours * sim.control_period_s,
        "rgbd_frames_per_s": steps / render_s,
        "physics_steps_per_s": steps / physics_s,
    }


def _recorder_figures(world_name: str, frames: int) -> dict:
    from sqlalchemy import insert

    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Frame, Recorder, encode_frame, make_engine
    from rdlnav.data.recorder import RecorderCfg
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(world_name)
    sim = Simulation(world)
    observations = []
    rollout(
        sim,
        ExpertController(world),
        steps=frames,
        on_step=lambda obs, cmd: observations.append((obs, cmd)),
    )
    sim.close()
    with tempfile.TemporaryDirectory() as tmp:
        engine = make_engine(Path(tmp) / "bench.db")
        rec = Recorder(engine)
        rec.start(world=world_name, driver="bench", control_period_s=0.4)
        t0 = time.perf_counter()
        for obs, cmd in observations:
            rec.add(obs, cmd)
        rec.stop()
        ours = frames / (time.perf_counter() - t0)
        rows = [
            encode_frame(1, i, obs, cmd, RecorderCfg()) | {"index": i + frames}
            for i, (obs, cmd) in enumerate(observations)
        ]
        t0 = time.perf_counter()
        with engine.begin() as conn:
            conn.execute(insert(Frame), rows)
        raw = frames / (time.perf_counter() - t0)
        engine.dispose()
    return {"recorder_frames_per_s": ours, "raw_insert_rows_per_s": raw}


def run_benchmarks(*, world: str, steps: int, as_json: bool) -> int:
    """Run the benchmarks and print them; returns the process exit code."""
    sim = _sim_figures(world, steps)
    rec = _recorder_figures(world, min(steps, 200))
    if as_json:
        print(json.dumps(sim | rec))
        return 0
    print(f"world {world}, {steps} control steps, cameras rendered every step")
    print(
        f"  headless control steps/s   {sim['control_steps_per_s']:8.1f}   "
        f"= {sim['real_time_factor']:.1f}x real time (goal >= {REAL_TIME_GOAL:.0f}x)"
    )
    print(
        f"  ceiling (mj_step + render) {sim['ceiling_steps_per_s']:8.1f}   "
        f"ratio {sim['control_steps_per_s'] / sim['ceiling_steps_per_s']:.2f} "
        f"(goal >= {CEILING_GOAL})"
    )
    print(f"  RGB-D frames/s (one pass)  {sim['rgbd_frames_per_s']:8.1f}")
    print(
        f"  recorder frames/s          {rec['recorder_frames_per_s']:8.1f}   "
        f"raw SQLite inserts of encoded rows/s {rec['raw_insert_rows_per_s']:.0f}"
    )
    return 0
