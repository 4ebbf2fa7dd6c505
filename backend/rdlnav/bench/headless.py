"""Figures measured in this process: headless simulation, the recorder, training, inference."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco

from rdlnav.world import BuiltWorld

__all__ = ["learning_figures", "recorder_figures", "sim_figures"]

_EPISODE_STEPS = 470  # the demonstrations' episode length, as in a reproduction


def sim_figures(world: BuiltWorld, steps: int, *, name: str) -> dict[str, Any]:
    """Headless control steps per second beside the ceiling: bare mj_step plus the render.

    Args:
        name: the world as the user named it, reported with the figures.
    """
    from rdlnav.control import ExpertController, rollout
    from rdlnav.sim import Simulation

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
    return {
        "world": name,
        "steps": result.steps,
        "control_steps_per_s": ours,
        "ceiling_steps_per_s": steps / (physics_s + render_s),
        "real_time_factor": ours * sim.control_period_s,
        "rgbd_frames_per_s": steps / render_s,
        "physics_steps_per_s": steps / physics_s,
    }


def _observations(world: BuiltWorld, frames: int) -> list[tuple[Any, float]]:
    """The expert's (observation, command) pairs of one drive of `frames` steps."""
    from rdlnav.control import ExpertController, rollout
    from rdlnav.sim import Simulation

    sim = Simulation(world)
    out: list[tuple[Any, float]] = []
    rollout(sim, ExpertController(world), steps=frames, on_step=lambda o, c: out.append((o, c)))
    sim.close()
    return out


def recorder_figures(world: BuiltWorld, frames: int) -> dict[str, float]:
    """Recorded frames per second beside raw SQLite inserts of the same encoded rows."""
    from sqlalchemy import insert

    from rdlnav.data import Frame, Recorder, encode_frame, make_engine
    from rdlnav.data.recorder import RecorderCfg

    observations = _observations(world, frames)
    with tempfile.TemporaryDirectory() as tmp:
        engine = make_engine(Path(tmp) / "bench.db")
        rec = Recorder(engine)
        rec.start(world=world.spec.name, driver="bench", control_period_s=0.4)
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


def _record_demos(world: BuiltWorld, engine: Any, frames: int) -> list[Any]:
    """Record `frames` noisy-expert frames in episodes; their observations."""
    from rdlnav.control import ExpertCfg, ExpertController, rollout
    from rdlnav.data import Recorder
    from rdlnav.sim import Simulation

    sim = Simulation(world)
    rec = Recorder(engine)
    observations: list[Any] = []
    for i in range(0, frames, _EPISODE_STEPS):
        rec.start(world=world.spec.name, driver="expert", control_period_s=0.4)
        rollout(
            sim,
            ExpertController(world, ExpertCfg(noise=0.5), seed=i),
            steps=min(_EPISODE_STEPS, frames - i),
            start=i // _EPISODE_STEPS,
            on_step=lambda o, c: (rec.add(o, c), observations.append(o)),
        )
        rec.stop()
    sim.close()
    return observations


def learning_figures(world: BuiltWorld, frames: int) -> dict[str, Any]:
    """Autoencoder + RDL training time on `frames` noisy-expert frames, and inference latency."""
    from rdlnav.data import make_engine
    from rdlnav.learning import TrainCfg, load_controller, train
    from rdlnav.learning.kinds import METHOD

    with tempfile.TemporaryDirectory() as tmp:
        engine = make_engine(Path(tmp) / "learn.db")
        observations = _record_demos(world, engine, frames)
        t0 = time.perf_counter()
        record = train(TrainCfg(controller=METHOD), engine=engine, models_dir=Path(tmp) / "m")
        train_s = time.perf_counter() - t0
        controller = load_controller(record.id, Path(tmp) / "m")
        t0 = time.perf_counter()
        for obs in observations:
            controller.act(obs)
        infer_ms = (time.perf_counter() - t0) / len(observations) * 1000
        engine.dispose()
    return {
        "train_frames": frames,
        "ae_plus_rdl_train_s": train_s,
        "inference_ms_per_step": infer_ms,
    }
