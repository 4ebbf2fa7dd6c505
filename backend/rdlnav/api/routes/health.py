"""The server's health and its live figures (real-time factor, threads, memory)."""

from __future__ import annotations

import asyncio
import os
import resource
import threading

from fastapi import APIRouter, Request

from rdlnav.api.deps import LiveDep
from rdlnav.api.schemas import Health, Metrics
from rdlnav.live import LiveSession

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.get("/health")
def health(request: Request) -> Health:
    """Whether the simulation runs, and on which world."""
    live: LiveSession = request.app.state.live
    world = live.world.spec.name if live.world else None
    return Health(status="ok" if live.alive else "degraded", simulation=live.alive, world=world)


def _rss_mb() -> float | None:
    """Resident memory now (Linux), in MB; None where /proc is not there."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
    except (OSError, IndexError, ValueError):
        return None
    return round(pages * os.sysconf("SC_PAGE_SIZE") / 2**20, 1)


@router.get("/metrics")
async def metrics(request: Request, live: LiveDep) -> Metrics:
    """Live figures: real-time factor, viewer pose updates, overrun ticks, tabs, and the
    server's threads, asyncio tasks and resident memory (what a leak would grow)."""
    return Metrics(
        threads=threading.active_count(),
        tasks=len(asyncio.all_tasks()),
        rss_mb=_rss_mb(),
        max_rss_mb=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        real_time_factor=live.state.get("real_time_factor"),
        viewer_updates_per_s=round(request.app.state.streamer.updates_per_s, 2),
        tick_overruns=live.tick_overruns,
        tabs=len(request.app.state.hub.clients),
    )
