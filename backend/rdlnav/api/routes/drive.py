"""Driving the live robot: its state, the driver, start/pause/reset, recording, and the model
the drive page offers to watch."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException
from pydantic import BaseModel, Field

from rdlnav.api.commands import run_command
from rdlnav.api.deps import LiveDep, ModelsDirDep
from rdlnav.api.routes.worlds import world_ref
from rdlnav.api.schemas import (
    ControlRequest,
    DriveRequest,
    RecordingStart,
    RecordingStarted,
    RecordingStopped,
    StatePublic,
)
from rdlnav.evaluation.reproduce import FULL
from rdlnav.learning import list_models
from rdlnav.learning.drivers import DriverError, parse_driver
from rdlnav.learning.kinds import KINDS, METHOD
from rdlnav.live import LiveSession
from rdlnav.live import commands as cmd

__all__ = ["router"]

router = APIRouter(prefix="/api")
SHOWCASE_WORLD = FULL.test_world  # controllers are judged there; none has trained on it


class ShowcaseModel(BaseModel):
    """A model the drive page offers to watch."""

    id: str
    shipped: bool = Field(description="it comes with the project (models/shipped/)")
    created_at: str


class Showcase(BaseModel):
    """What the drive page's first screen offers to watch besides the expert."""

    label: str = Field(description="the paper's method, as tables name it")
    model: ShowcaseModel | None = Field(
        description="its newest shipped model, else its newest model, else null"
    )
    missing: str | None = Field(description="how to get one, when there is none")
    world: str = Field(description="the world it drives in: the Test world, never trained on")


@router.get("/state")
def state(live: LiveDep) -> StatePublic:
    """The live robot: pose, driver, recording, failures so far."""
    return StatePublic.model_validate(live.state)


@router.post("/drive")
async def drive(body: DriveRequest, live: LiveDep) -> StatePublic:
    """Hand the robot to a driver (keyboard, expert, random or model:ID) and start driving;
    with `world`, load that world first, in the same step."""
    try:
        driver = parse_driver(body.driver)
    except DriverError as e:
        raise HTTPException(422, f"driver: {e}") from None
    world = _checked_world(body.world, live)
    await run_command(live, cmd.SetDriver(driver=driver, world=world), timeout=120)
    return StatePublic.model_validate(live.state)


def _checked_world(name: str | None, live: LiveSession) -> str | None:
    """The world to load first: None, a world of worlds/ or gen:N, or a world file the server
    loaded itself (the served world outside worlds/); else 422."""
    return None if name is None else world_ref(name, live=live)


@router.post("/control")
async def control(body: ControlRequest, live: LiveDep) -> StatePublic:
    """Start, pause, reset at the current start pose, or move on to the next start pose."""
    await run_command(live, cmd.Action(kind=body.action))
    return StatePublic.model_validate(live.state)


@router.post("/recording/start")
async def recording_start(live: LiveDep, body: RecordingStart | None = None) -> RecordingStarted:
    """Start recording an episode of the live drive."""
    body = body or RecordingStart()
    ep = await run_command(
        live, cmd.StartRecording(operator=body.operator, notes=body.notes, tags=body.tags)
    )
    return RecordingStarted(episode_id=ep)


@router.post("/recording/stop")
async def recording_stop(live: LiveDep) -> RecordingStopped:
    """Stop recording; the episode is complete."""
    return RecordingStopped(**await run_command(live, cmd.StopRecording()))


@router.get("/drive/showcase")
def showcase(models_dir: ModelsDirDep) -> Showcase:
    """The model of the paper's method to watch, the newest shipped one, else the newest, and
    the world to watch it in (the Test world)."""
    models = list_models(models_dir, METHOD)
    pick = next((m for m in models if m.shipped), models[0] if models else None)
    label = KINDS[METHOD].label
    if pick is None:
        return Showcase(
            label=label,
            model=None,
            missing=(
                f"no {label} model yet: train one on the Train & models page "
                f"(or run `rdlnav train --controller {METHOD}`)"
            ),
            world=SHOWCASE_WORLD,
        )
    found = ShowcaseModel(id=pick.id, shipped=pick.shipped, created_at=pick.created_at)
    return Showcase(label=label, model=found, missing=None, world=SHOWCASE_WORLD)
