"""Benchmarks: each figure is printed beside its ceiling (the raw cost of the same work).

The world is loaded once; the figures measured in this process drive it, the ones measured
through a served app name it to `rdlnav serve`.
"""

from __future__ import annotations

import json
from typing import Any

from rdlnav.bench.headless import learning_figures, recorder_figures, sim_figures
from rdlnav.bench.server import labeler_figures, soak_figures, teleop_figures

__all__ = ["run_benchmarks"]

REAL_TIME_GOAL = 15.0
CEILING_GOAL = 0.8
KEY_LATENCY_GOAL_MS = 100
POSE_HZ_GOAL = 30
TRAIN_GOAL_S = 120
INFER_GOAL_MS = 1.0
SOAK_GOAL_RTF = 0.9
LABELER_FRAMES = 18_000


def run_benchmarks(
    *,
    world: str,
    steps: int,
    as_json: bool,
    trials: int = 20,
    learning_frames: int = 5640,
    soak_s: float = 0,
) -> int:
    """Run the benchmarks and print them; returns the process exit code."""
    if soak_s:
        soak = soak_figures(world, soak_s)
        print(json.dumps(soak) if as_json else _soak_line(soak, soak_s))
        return 0
    from rdlnav.world import load_world

    built = load_world(world)
    sim = sim_figures(built, steps, name=world)
    rec = recorder_figures(built, min(steps, 200))
    tele = teleop_figures(world, trials)
    learn = learning_figures(built, learning_frames) if learning_frames else {}
    lab = labeler_figures(built, world, LABELER_FRAMES)
    if as_json:
        print(json.dumps(sim | rec | tele | learn | lab))
    else:
        _print_figures(world, steps, sim, rec, tele, learn, lab)
    return 0


def _soak_line(soak: dict[str, Any], seconds: float) -> str:
    return (
        f"soak: {soak['soak_tabs']} tabs (10 watchers and a driver) for "
        f"{seconds:.0f} s: real-time factor min {soak['soak_real_time_factor_min']:.2f}, "
        f"mean {soak['soak_real_time_factor_mean']:.2f} (goal >= {SOAK_GOAL_RTF}); resident "
        f"memory {soak['soak_rss_mb_first_quarter_end']:.0f} MB after the first quarter, "
        f"{soak['soak_rss_mb_end']:.0f} MB at the end (goal: flat)"
    )


def _print_figures(
    world: str,
    steps: int,
    sim: dict[str, Any],
    rec: dict[str, Any],
    tele: dict[str, Any],
    learn: dict[str, Any],
    lab: dict[str, Any],
) -> None:
    """The figures beside their goals, one line each."""
    print(f"world {world}, {steps} control steps, cameras rendered every step")
    lines = [*_headless_lines(sim, rec), *_teleop_lines(tele), *_learning_lines(learn)]
    lines.append(
        f"  labeler, {lab['labeler_episode_frames']}-frame episode: tracks in one request "
        f"{lab['labeler_tracks_s']:.2f} s; a frame's two images p50 "
        f"{lab['labeler_frame_images_ms_p50']:.0f} ms, p95 "
        f"{lab['labeler_frame_images_ms_p95']:.0f} ms (goal p95 < 100 ms)"
    )
    for line in lines:
        print(line)


def _headless_lines(sim: dict[str, Any], rec: dict[str, Any]) -> list[str]:
    return [
        f"  headless control steps/s   {sim['control_steps_per_s']:8.1f}   "
        f"= {sim['real_time_factor']:.1f}x real time (goal >= {REAL_TIME_GOAL:.0f}x)",
        f"  ceiling (mj_step + render) {sim['ceiling_steps_per_s']:8.1f}   "
        f"ratio {sim['control_steps_per_s'] / sim['ceiling_steps_per_s']:.2f} "
        f"(goal >= {CEILING_GOAL})",
        f"  RGB-D frames/s (one pass)  {sim['rgbd_frames_per_s']:8.1f}",
        f"  recorder frames/s          {rec['recorder_frames_per_s']:8.1f}   "
        f"raw SQLite inserts of encoded rows/s {rec['raw_insert_rows_per_s']:.0f}   ratio "
        f"{rec['recorder_frames_per_s'] / rec['raw_insert_rows_per_s']:.2f} (the recorder also "
        f"encodes the images)",
    ]


def _teleop_lines(tele: dict[str, Any]) -> list[str]:
    return [
        f"  teleop key-to-motion ms    p50 {tele['key_to_motion_ms_p50']:.0f}, "
        f"p95 {tele['key_to_motion_ms_p95']:.0f}   (goal p95 < {KEY_LATENCY_GOAL_MS} ms; "
        f"includes the 30 Hz state stream)",
        f"  viewer pose updates/s      {tele['viewer_pose_updates_per_s']:8.1f}   "
        f"(goal >= {POSE_HZ_GOAL}); live sim {tele['live_real_time_factor']}x real time",
    ]


def _learning_lines(learn: dict[str, Any]) -> list[str]:
    if not learn:
        return []
    return [
        f"  autoencoder + RDL training {learn['ae_plus_rdl_train_s']:8.1f} s on "
        f"{learn['train_frames']} frames (goal < {TRAIN_GOAL_S} s)",
        f"  inference per control step {learn['inference_ms_per_step']:8.3f} ms "
        f"(goal < {INFER_GOAL_MS} ms; {100 * learn['inference_ms_per_step'] / 400:.2f}% of "
        f"the 400 ms control period)",
    ]
