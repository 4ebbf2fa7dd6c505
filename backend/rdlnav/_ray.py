"""Connecting to a Ray cluster (RDLNAV_RAY_ADDRESS): one place for how rdlnav joins it."""

from __future__ import annotations

import os

__all__ = ["ensure_ray"]


def ensure_ray(address: str) -> None:
    """Join the cluster at `address` once per process; tasks render with EGL like here."""
    import ray

    if ray.is_initialized():
        return
    ray.init(
        address=address,
        runtime_env={"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}},
        log_to_driver=False,
        logging_level="ERROR",
    )
