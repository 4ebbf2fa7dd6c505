"""Worlds: the worlds there are to choose, their geometry, and switching the live world."""

from __future__ import annotations

import re
from functools import lru_cache

from fastapi import APIRouter, HTTPException

from rdlnav.api.commands import run_command
from rdlnav.api.deps import LiveDep
from rdlnav.api.schemas import StatePublic, WorldChoice, WorldGeometry, WorldRequest
from rdlnav.evaluation.reproduce import FULL
from rdlnav.live import LiveSession
from rdlnav.live import commands as cmd
from rdlnav.settings import get_settings
from rdlnav.world import (
    GENERATED_PREFIX,
    WorldFileError,
    generated_seed,
    list_worlds,
    load_world,
    load_world_spec,
    resolve_world_path,
)

__all__ = ["router", "world_file", "world_ref"]

router = APIRouter(prefix="/api")
OFFERED_GENERATED = FULL.generated_worlds  # the evaluation's generated worlds, tuned on by none
_RECORDED = re.compile(r"gen-([0-9]{1,10})")  # the name a generated world's runs carry


def world_ref(name: str, status: int = 422, live: LiveSession | None = None) -> str:
    """The name to load the world `name` names: a world of worlds/, `gen:N`, `gen-N` (the name
    generated world N's episodes carry), or (given `live`) the name of a world file the live
    session loaded itself, such as the served world outside worlds/; else an HTTP error naming
    it and the choices. The names of worlds/ and gen:N win over a loaded file's."""
    try:
        return _named(name, status)
    except HTTPException:
        if live is not None and live.loaded_from(name) is not None:
            return name
        raise


def world_file(name: str, live: LiveSession, status: int = 422) -> str:
    """What `load_world` takes here for the world `name`: world_ref's name, or the file of a
    world the live session loaded itself."""
    try:
        return _named(name, status)
    except HTTPException:
        if (path := live.loaded_from(name)) is not None:
            return path
        raise


def _named(name: str, status: int) -> str:
    """A world of worlds/ or a generated world, by name; else an HTTP error."""
    if name in list_worlds():
        return name
    if (m := _RECORDED.fullmatch(name)) is not None:
        name = f"{GENERATED_PREFIX}{m.group(1)}"
    try:
        if generated_seed(name) is not None:
            return name
    except WorldFileError as e:
        raise HTTPException(status, str(e)) from None
    raise HTTPException(
        status,
        f"world: no world named {name!r}; known: {list_worlds()}, or {GENERATED_PREFIX}N "
        f"for generated world N (for example {OFFERED_GENERATED[0]})",
    )


@lru_cache(maxsize=32)
def _choice(name: str) -> WorldChoice:
    """A world as the pages offer it (a generated world is made once per process)."""
    spec = load_world_spec(resolve_world_path(name, get_settings().worlds_dir))
    return WorldChoice(
        name=name,
        world=spec.name,
        generated=generated_seed(name) is not None,
        starts=len(spec.starts),
        description=spec.description,
    )


@router.get("/worlds")
def worlds() -> list[str]:
    """The names of the world files in worlds/."""
    return list_worlds()


@router.get("/worlds/choices")
def world_choices() -> list[WorldChoice]:
    """The worlds the pages offer: those of worlds/, then the evaluation's generated worlds."""
    return [_choice(name) for name in (*list_worlds(), *OFFERED_GENERATED)]


@router.post("/world")
async def switch_world(body: WorldRequest, live: LiveDep) -> StatePublic:
    """Load another world into the live simulation: a world of worlds/, `gen:N`, or one the
    server has loaded before (the world file it was started with, wherever it lies)."""
    name = world_ref(body.world, live=live)
    await run_command(live, cmd.SwitchWorld(world=name), timeout=120)
    return StatePublic.model_validate(live.state)


@router.get("/worlds/{name}/geometry")
def world_geometry(name: str, live: LiveDep) -> WorldGeometry:
    """Route, pits, holes and extent of a world, for top-down maps."""
    world = load_world(world_file(name, live, status=404))
    t = world.spec.terrain
    return WorldGeometry(
        route=world.route.vertices.round(3).tolist(),
        extent=world.terrain.extent,
        pits=[p.model_dump() for p in t.pits],
        holes=[h.model_dump() for h in t.holes],
    )
