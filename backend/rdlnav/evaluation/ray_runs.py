"""Evaluation runs as Ray tasks, one task per run (RDLNAV_RAY_ADDRESS).

A task carries what its run needs: the run's spec, the model's files (model.json and
model.safetensors) and the world file's text. So a worker on another machine needs only the
rdlnav package installed (with its worlds/robot.xml), not the driver's models/ or worlds/
folders. A run is a function of its spec and those files, so the results equal the local
executor's for the same seeds.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from rdlnav.evaluation.run import RunSpec, run_one

__all__ = ["run_on_ray"]

_MODEL_FILES = ("model.json", "model.safetensors")


def _run_shipped(spec: RunSpec, model_files: dict[str, bytes], world_text: str) -> dict[str, Any]:
    """The task body: lay the shipped files in a temporary folder and run there."""
    with tempfile.TemporaryDirectory(prefix="rdlnav-run-") as tmp:
        world = Path(tmp) / Path(spec.world).name
        world.write_text(world_text, encoding="utf-8")
        model = spec.model
        if model_files:
            folder = Path(tmp) / "models" / Path(spec.model).name
            folder.mkdir(parents=True)
            for name, data in model_files.items():
                (folder / name).write_bytes(data)
            model = str(folder)
        return run_one(replace(spec, world=str(world), model=model))


def run_on_ray(
    specs: Sequence[RunSpec],
    *,
    address: str,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Submit one Ray task per run and gather the results in spec order."""
    import ray

    from rdlnav._ray import ensure_ray

    ensure_ray(address)
    task = ray.remote(num_cpus=1)(_run_shipped)
    files: dict[str, dict[str, bytes]] = {}
    refs = []
    for spec in specs:
        if spec.model != "expert" and spec.model not in files:
            files[spec.model] = {n: (Path(spec.model) / n).read_bytes() for n in _MODEL_FILES}
        world_text = Path(spec.world).read_text(encoding="utf-8")
        refs.append(task.remote(spec, files.get(spec.model, {}), world_text))
    results: list[dict[str, Any] | None] = [None] * len(refs)
    index = {ref: i for i, ref in enumerate(refs)}
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        i = index[done[0]]
        results[i] = ray.get(done[0])
        if on_done:
            on_done(results[i])  # type: ignore[arg-type]
    return results  # type: ignore[return-value]
