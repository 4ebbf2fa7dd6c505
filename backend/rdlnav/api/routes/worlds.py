"""Worlds: the world files there are, their geometry, and switching the live world."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException

from rdlnav.api.commands import run_command
from rdlnav.api.deps import LiveDep
from rdlnav.api.schemas import StatePublic, WorldGeometry, WorldRequest
from rdlnav.live import commands as cmd
from rdlnav.world import list_worlds, load_world

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.get("/worlds")
def worlds() -> list[str]:
    """The names of the world files in worlds/."""
    return list_worlds()


@router.post("/world")
async def switch_world(body: WorldRequest, live: LiveDep) -> StatePublic:
    """Load another world into the live simulation."""
    if body.world not in list_worlds():
        raise HTTPException(
            404, f"world: no world named {body.world!r} in worlds/; known: {list_worlds()}"
        )
    await run_command(live, cmd.SwitchWorld(world=body.world), timeout=120)
    return StatePublic.model_validate(live.state)


@router.get("/worlds/{name}/geometry")
def world_geometry(name: str) -> WorldGeometry:
    """Route, pits, holes and extent of a world, for top-down maps."""
    if name not in list_worlds():
        raise HTTPException(404, f"world {name!r} is not a world file in worlds/")
    world = load_world(name)
    t = world.spec.terrain
    return WorldGeometry(
        route=world.route.vertices.round(3).tolist(),
        extent=world.terrain.extent,
        pits=[p.model_dump() for p in t.pits],
        holes=[h.model_dump() for h in t.holes],
    )
