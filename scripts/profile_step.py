"""Where a control step's time goes: a learned controller drives a world headless while the
render, the read-back of the pixels, the physics, the perception and the network are timed.

    MUJOCO_GL=egl .venv/bin/python scripts/profile_step.py                  # shipped RDL, Test
    MUJOCO_GL=egl .venv/bin/python scripts/profile_step.py --model expert --steps 900

Run it on a quiet machine: every figure is wall-clock milliseconds per control step, the mean
over one drive of --steps from start pose 0 (its reset included) after a 50-step drive that
warms up the renderer and the network. The rest is what the rollout does around these calls.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import mujoco


def _timed(table: dict[str, float], name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:  # noqa: ANN401
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            table[name] += time.perf_counter() - t0

    return wrapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="model id or expert (default: shipped RDL)")
    ap.add_argument("--world", default="test")
    ap.add_argument("--steps", type=int, default=600)
    args = ap.parse_args()

    from rdlnav.control import ExpertController, rollout
    from rdlnav.learning.controller import load_controller
    from rdlnav.learning.registry import list_models
    from rdlnav.perception.features import Perception
    from rdlnav.settings import Settings
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(args.world)
    models_dir = Settings().shipped_models_dir
    if args.model == "expert":
        controller: Any = ExpertController(world)
    else:
        ref = args.model or next(m.id for m in list_models(models_dir, "rdl") if m.shipped)
        controller = load_controller(ref, models_dir)

    table: dict[str, float] = defaultdict(float)
    mujoco.mjr_render = _timed(table, "mjr_render", mujoco.mjr_render)
    mujoco.mjr_readPixels = _timed(table, "mjr_readPixels", mujoco.mjr_readPixels)
    mujoco.mjv_updateScene = _timed(table, "mjv_updateScene", mujoco.mjv_updateScene)
    mujoco.mj_step = _timed(table, "mj_step (all substeps)", mujoco.mj_step)
    Perception.compute = _timed(table, "perception", Perception.compute)
    controller.act = _timed(table, "controller.act", controller.act)

    sim = Simulation(world)
    warm = 50
    rollout(sim, controller, steps=warm, start=0)
    table.clear()
    t0 = time.perf_counter()
    rollout(sim, controller, steps=args.steps, start=0)
    total = time.perf_counter() - t0
    sim.close()
    print(f"{args.steps} control steps of {type(controller).__name__} on {args.world}:")
    for name, s in sorted(table.items(), key=lambda kv: -kv[1]):
        print(f"  {name:<24} {s / args.steps * 1000:6.2f} ms")
    rest = total - sum(table.values())
    print(f"  {'the rest':<24} {rest / args.steps * 1000:6.2f} ms")
    print(f"  {'a control step':<24} {total / args.steps * 1000:6.2f} ms")


if __name__ == "__main__":
    main()
