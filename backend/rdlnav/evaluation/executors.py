"""Where runs run: one after another here, in a pool of spawned processes, or on Ray.

Runs are independent and each is deterministic given its spec, so the executor changes how
long an evaluation takes, never its numbers.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from typing import Any

from rdlnav.evaluation.run import RunSpec, run_one

__all__ = ["OnDone", "default_workers", "run_many"]

OnDone = Callable[[dict[str, Any]], None]


def default_workers(n_runs: int) -> int:
    """One worker per core, no more than there are runs."""
    return max(1, min(n_runs, os.cpu_count() or 1))


def _in_order(specs: Sequence[RunSpec], on_done: OnDone | None) -> list[dict[str, Any]]:
    """Every run in this process, one after another."""
    results = []
    for spec in specs:
        results.append(run_one(spec))
        if on_done:
            on_done(results[-1])
    return results


def _in_pool(
    specs: Sequence[RunSpec], workers: int, on_done: OnDone | None
) -> list[dict[str, Any]]:
    """Every run in a pool of `workers` spawned processes; results in spec order."""
    results: list[dict[str, Any] | None] = [None] * len(specs)
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(run_one, spec): i for i, spec in enumerate(specs)}
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if on_done:
                on_done(results[i])  # type: ignore[arg-type]
    return results  # type: ignore[return-value]


def run_many(
    specs: Sequence[RunSpec], *, workers: int | None = None, on_done: OnDone | None = None
) -> list[dict[str, Any]]:
    """Run every spec, `workers` at a time in spawned processes; results in spec order.

    With one worker the runs go one after another in this process (no pool to start, and the
    only choice inside a daemonic job process). With RDLNAV_RAY_ADDRESS set, each run is one
    task on that Ray cluster instead (`workers` is then the cluster's business).
    """
    from rdlnav.settings import get_settings

    address = get_settings().ray_address
    if address:
        from rdlnav.evaluation.ray_runs import run_on_ray

        return run_on_ray(specs, address=address, on_done=on_done)
    workers = workers or default_workers(len(specs))
    if workers <= 1 or len(specs) <= 1:
        return _in_order(specs, on_done)
    return _in_pool(specs, workers, on_done)
