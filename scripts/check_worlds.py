"""Drive the clean expert round generated worlds and print its failures per seed and start.

    .venv/bin/python scripts/check_worlds.py                 # seeds 101 to 120, starts 0 and 1
    .venv/bin/python scripts/check_worlds.py --seeds 101 102 --steps 600

The expert is the reference: a world it falls in is a layout to fix, not an expert to tune.
Exits 1 if the expert fell anywhere.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def drive(seed: int, start: int, steps: int) -> dict[str, Any]:
    """One drive of the clean expert on gen:seed from start pose `start`."""
    from rdlnav.control import rollout
    from rdlnav.control.expert import ExpertController
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(f"gen:{seed}")
    sim = Simulation(world)
    falls: list[tuple[float, float]] = []
    was = [False]

    def on_step(obs: Any, _command: float) -> None:
        falling = obs.failures.as_dict()["falling"]
        if falling and not was[0]:
            falls.append((round(obs.pose.x, 1), round(obs.pose.y, 1)))
        was[0] = bool(falling)

    try:
        result = rollout(sim, ExpertController(world), steps=steps, start=start, on_step=on_step)
    finally:
        sim.close()
    info = {"seed": seed, "start": start, "length_m": world.route.length, "falls_at": falls}
    return info | result.as_dict()


HEAD = (
    f"{'world':>8} {'route m':>7} {'start':>5} {'m':>6} {'falls':>5} {'near':>5} {'far':>5} "
    f"{'lost':>5}  falls at"
)


def _row(r: dict[str, Any]) -> str:
    """One drive's line of the table: its world, start, distance and failure counts."""
    f = r["failures"]
    return (
        f"{'gen:' + str(r['seed']):>8} {r['length_m']:7.1f} {r['start']:5d} "
        f"{r['distance_m']:6.0f} {f['falling']:5d} {f['too_near_wall']:5d} "
        f"{f['too_far_wall']:5d} {f['lost_trajectory']:5d}  {r['falls_at'] or ''}"
    )


def main() -> int:
    """Drive every seed from every start, print the table and a summary."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=list(range(101, 121)))
    p.add_argument("--starts", type=int, nargs="+", default=[0, 1])
    p.add_argument("--steps", type=int, default=1800)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = p.parse_args()
    jobs = [(seed, start) for seed in args.seeds for start in args.starts]
    print(HEAD, flush=True)
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(drive, seed, start, args.steps) for seed, start in jobs]
        rows = []
        for future in futures:  # in order of seed and start, each as soon as it is done
            rows.append(future.result())
            print(_row(rows[-1]), flush=True)
    total = {k: sum(r["failures"][k] for r in rows) for k in rows[0]["failures"]}
    fell = sum(1 for r in rows if r["failures"]["falling"])
    print(
        f"{len(rows)} drives of {args.steps} steps on {len(args.seeds)} worlds: "
        f"{fell} with a fall; steps too near the wall {total['too_near_wall']}, "
        f"too far {total['too_far_wall']}, lost {total['lost_trajectory']}"
    )
    return 1 if fell else 0


if __name__ == "__main__":
    sys.exit(main())
