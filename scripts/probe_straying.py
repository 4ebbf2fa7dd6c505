"""Probe where and why a learned controller strays from the wall, on one world.

For each model, one closed-loop run of `--steps` control steps from start pose `--start`
(default: the model's seed); per step it keeps the pose, the distance to the wall, the failure
flags, the model's raw output, the noiseless expert's command for the same observation, the
feature vector and (for RDL) the Elman state. Prints, per model, the failure counts, and
where the too-far steps are, what the model and the expert command there, and how saturated
the Elman state is. `--out` saves every step as an .npz per model.

    python scripts/probe_straying.py --world train MODEL_DIR [MODEL_DIR ...] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np


def _drive(model: Path, world_name: str, steps: int, start: int) -> dict[str, np.ndarray]:
    """One run of `model`; its per-step record as arrays."""
    import torch

    from rdlnav.control import COMMANDS, ExpertController
    from rdlnav.evaluation.pits import PitEncounters
    from rdlnav.learning.controller import load_controller
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    torch.set_num_threads(1)
    world = load_world(world_name)
    sim = Simulation(world)
    ctl = load_controller(model, model.parent)
    expert = ExpertController(world)
    rows: dict[str, list[Any]] = {k: [] for k in _KEYS}
    pits, falling = PitEncounters(world), False
    ctl.reset()
    obs = sim.reset(start)
    try:
        for _ in range(steps):
            pits.update(obs, fell=obs.failures.falling and not falling)
            falling = obs.failures.falling
            raw = ctl.raw_output(obs.features.vector.astype(np.float32))
            state = ctl._state
            flags = obs.failures.as_dict()
            rows["xy"].append((obs.pose.x, obs.pose.y))
            rows["route_s"].append(obs.route_s)
            rows["wall"].append(obs.wall_distance_m)
            rows["raw"].append(raw)
            rows["expert"].append(expert.clean_command(obs))
            rows["features"].append(obs.features.vector)
            rows["hidden"].append(
                state.numpy().reshape(-1) if isinstance(state, torch.Tensor) else np.zeros(1)
            )
            for k in ("too_far_wall", "too_near_wall", "falling", "lost_trajectory"):
                rows[k].append(flags[k])
            obs = sim.step(COMMANDS.apply(raw, ctl.mode))  # as rollout: the state is kept
    finally:
        sim.close()
    return {k: np.asarray(v) for k, v in rows.items()} | {"pits_met": np.asarray(pits.met)}


_KEYS = (
    "xy",
    "route_s",
    "wall",
    "raw",
    "expert",
    "features",
    "hidden",
    "too_far_wall",
    "too_near_wall",
    "falling",
    "lost_trajectory",
)


def _events(flags: np.ndarray) -> int:
    """How many runs of consecutive True values."""
    f = flags.astype(int)
    return int(np.sum(np.diff(np.concatenate([[0], f])) == 1))


def summary(rec: dict[str, np.ndarray]) -> dict[str, Any]:
    """Failure counts and what happens on the too-far steps."""
    far = rec["too_far_wall"].astype(bool)
    h = rec["hidden"]
    sat = float(np.mean((h < 0.02) | (h > 0.98))) if h.shape[1] > 1 else float("nan")
    out: dict[str, Any] = {
        "too_far": int(far.sum()),
        "too_near": int(rec["too_near_wall"].sum()),
        "falls": _events(rec["falling"]),
        "lost": _events(rec["lost_trajectory"]),
        "pits_met": int(rec["pits_met"]),
        "hidden_saturated_share": round(sat, 3),
    }
    if far.any():
        out["far_at_route_s"] = sorted({int(s // 5 * 5) for s in rec["route_s"][far]})
        out["far_raw_mean"] = round(float(rec["raw"][far].mean()), 2)
        out["far_expert_mean"] = round(float(rec["expert"][far].mean()), 2)
        out["far_max_wall_m"] = round(float(rec["wall"][far].max()), 2)
        out["far_hidden_saturated_share"] = round(
            float(np.mean((h[far] < 0.02) | (h[far] > 0.98))) if h.shape[1] > 1 else 0.0, 3
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="+", type=Path)
    ap.add_argument("--world", default="train")
    ap.add_argument("--steps", type=int, default=1800)
    ap.add_argument("--start", type=int, default=None, help="default: the model's seed")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    for model in args.models:
        meta = json.loads((model / "model.json").read_text())
        start = args.start if args.start is not None else int(meta["config"].get("seed", 0))
        rec = _drive(model, args.world, args.steps, start)
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(args.out / f"{model.name}.npz", **rec)
        print(json.dumps({"model": model.name, "start": start} | summary(rec)), flush=True)


if __name__ == "__main__":
    main()
