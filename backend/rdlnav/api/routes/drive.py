"""Driving the live robot: its state, the driver, start/pause/reset, and recording."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException

from rdlnav.api.commands import run_command
from rdlnav.api.deps import LiveDep
from rdlnav.api.schemas import (
    ControlRequest,
    DriveRequest,
    RecordingStart,
    RecordingStarted,
    RecordingStopped,
    StatePublic,
)
from rdlnav.learning.drivers import DriverError, parse_driver
from rdlnav.live import commands as cmd

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.get("/state")
def state(live: LiveDep) -> StatePublic:
    """The live robot: pose, driver, recording, failures so far."""
    return StatePublic.model_validate(live.state)


@router.post("/drive")
async def drive(body: DriveRequest, live: LiveDep) -> StatePublic:
    """Hand the robot to a driver (keyboard, expert, random or model:ID) and start driving."""
    try:
        driver = parse_driver(body.driver)
    except DriverError as e:
        raise HTTPException(422, f"driver: {e}") from None
    await run_command(live, cmd.SetDriver(driver=driver))
    return StatePublic.model_validate(live.state)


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
