"""Request and response models of the HTTP API."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from rdlnav.data import EpisodePublic

__all__ = [
    "ControlRequest",
    "DriveRequest",
    "EpisodePublic",
    "Health",
    "PosePublic",
    "RecordingStart",
    "RecordingStarted",
    "RecordingStopped",
    "StatePublic",
    "WorldRequest",
]


class _In(BaseModel):
    model_config = ConfigDict(extra="forbid")


class DriveRequest(_In):
    driver: str = Field(description='"keyboard", "expert", "random" or "model:ID"', max_length=200)


class ControlRequest(_In):
    action: Literal["start", "pause", "reset", "next_start"]


class RecordingStart(_In):
    operator: str | None = Field(default=None, max_length=100)
    notes: str = Field(default="", max_length=10_000)
    tags: list[str] = Field(default_factory=list, max_length=50)


class WorldRequest(_In):
    world: str = Field(max_length=200)


class RecordingStarted(BaseModel):
    episode_id: int


class RecordingStopped(BaseModel):
    episode_id: int
    frames: int


class Health(BaseModel):
    status: Literal["ok", "degraded"]
    simulation: bool
    world: str | None


class PosePublic(BaseModel):
    x: float
    y: float
    yaw: float = Field(description="degrees")


class StatePublic(BaseModel):
    """The live robot, as `GET /api/state` returns it."""

    world: str
    pose: PosePublic
    command: float = Field(description="heading change in effect, degrees per control step")
    driving: bool
    driver: str
    takeover: bool = Field(description="a person holds a key while a model drives")
    intervention: int | None = Field(description="episode recording the current takeover")
    replaying: int | None = Field(default=None, description="episode being replayed in 3D")
    recording: int | None = Field(description="id of the episode being recorded, or null")
    episode_frames: int
    steps: int
    speed_mps: float
    yaw_rate_dps: float
    control_period_s: float
    start_index: int
    wall_distance_m: float
    keys: list[str]
    failures: dict[str, int]
    real_time_factor: float | None
    t: float
    error: str | None = Field(
        default=None, description="what went wrong last, e.g. a recording the disk refused"
    )
