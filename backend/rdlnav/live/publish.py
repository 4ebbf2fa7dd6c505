"""Snapshots the live session publishes: the state, the camera frame and the robot's poses.

Each is built whole and then swapped in, so readers on other threads take them without locks.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.recording import Recordings
from rdlnav.live.snapshots import CameraFrame, RobotPoses, depth_colormap, jpeg
from rdlnav.live.world_state import Run, WorldState
from rdlnav.sim import Simulation

__all__ = ["camera_frame", "robot_poses", "state_snapshot"]

_ROBOT_BODIES = ("robot", "wheel_fl", "wheel_rl", "wheel_fr", "wheel_rr")


def camera_frame(
    rgb: np.ndarray,
    depth: np.ndarray,
    cells: np.ndarray,
    *,
    previous: CameraFrame | None,
    depth_max_m: float,
) -> CameraFrame:
    """The camera view as JPEGs (colour, and depth as a colour map) with the guideline cells."""
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    return CameraFrame(
        version=(previous.version + 1) if previous else 1,
        rgb_jpeg=jpeg(bgr),
        depth_jpeg=jpeg(depth_colormap(depth, depth_max_m)),
        guide_cells=cells.tolist(),
    )


def robot_poses(
    sim: Simulation,
    run: Run,
    *,
    previous: RobotPoses | None,
    world_version: int,
    trail_every_s: float,
) -> RobotPoses:
    """The robot's body poses now, with the trail (a point added every `trail_every_s`)."""
    d, m = sim.data, sim.model
    bodies = {}
    for name in _ROBOT_BODIES:
        bid = m.body(name).id
        bodies[name] = (
            tuple(float(v) for v in d.xpos[bid]),
            tuple(float(v) for v in d.xquat[bid]),
        )
    if d.time - run.last_trail_t >= trail_every_s:
        run.trail.append(bodies["robot"][0])
        run.last_trail_t = d.time
    return RobotPoses(
        version=(previous.version + 1) if previous else 1,
        world_version=world_version,
        bodies=bodies,
        trail=tuple(run.trail),
    )


def _real_time_factor(run: Run) -> float | None:
    """Simulated seconds per wall-clock second over the last few seconds of driving."""
    if len(run.rt_window) <= 1:
        return None
    (w0, s0), (w1, s1) = run.rt_window[0], run.rt_window[-1]
    return round((s1 - s0) / (w1 - w0), 3) if w1 > w0 else None


def state_snapshot(
    w: WorldState,
    *,
    world_version: int,
    keyboard: KeyboardController,
    recordings: Recordings,
    error: str | None,
) -> dict[str, Any]:
    """The live robot and session as `GET /api/state` and the websocket show them."""
    run, obs, sim = w.run, w.run.obs, w.sim
    x, y, yaw, speed, yaw_rate = sim.kinematics()
    replay = w.replay.status(sim.control_period_s) if w.replay else None
    if replay is not None:
        speed = replay["speed_mps"]  # a replayed pose is placed, not driven: no velocity
    return {
        "world": w.world.spec.name,
        "world_version": world_version,
        "t": round(float(sim.data.time), 3),
        "pose": {"x": x, "y": y, "yaw": yaw},
        "roll_deg": obs.pose.roll_deg,
        "pitch_deg": obs.pose.pitch_deg,
        "yaw_rate_dps": yaw_rate,
        "speed_mps": speed,
        "command": sim.step_command if (w.running and run.in_step) else 0.0,
        "driving": w.running,
        "driver": w.driver_name,
        "takeover": w.model_driving and bool(keyboard.held),
        "intervention": recordings.takeover.episode_id,
        "replaying": w.replay.episode_id if w.replay else None,
        "replay": replay,
        "keys": keyboard.held,
        "recording": recordings.episode.episode_id,
        "episode_frames": recordings.episode.frames if recordings.episode.recording else 0,
        "steps": run.steps,
        "control_period_s": sim.control_period_s,
        "start_index": run.start_index,
        "wall_distance_m": obs.wall_distance_m,
        "failures": run.counts.as_dict(),
        "flags": obs.failures.as_dict(),
        "real_time_factor": _real_time_factor(run),
        "error": error,
    }
