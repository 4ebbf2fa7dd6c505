"""Request and response models of the HTTP API."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from rdlnav.api.deps import MAX_ROW_ID, Body, RowIdItem
from rdlnav.data import EpisodePublic, LabelEdit
from rdlnav.data.queries import BulkAction, EpisodeRow

__all__ = [
    "MAX_TAGS",
    "MAX_TAG_CHARS",
    "BulkDone",
    "BulkRequest",
    "ControlRequest",
    "DataCheck",
    "DriveRequest",
    "EditPublic",
    "EditRequest",
    "EpisodePublic",
    "EpisodeRow",
    "ExpertTrack",
    "ExportDone",
    "ExportRequest",
    "FindingPublic",
    "GridPreview",
    "Health",
    "KindPublic",
    "Metrics",
    "PosePublic",
    "RecordingStart",
    "RecordingStarted",
    "RecordingStopped",
    "ReplayPublic",
    "ReplayStarted",
    "StatePublic",
    "Tag",
    "Tags",
    "WorldChoice",
    "WorldGeometry",
    "WorldRequest",
]


class _In(Body):
    model_config = ConfigDict(extra="forbid")


# An episode's tags, as REST bodies and the teleop WebSocket alike take them.
MAX_TAG_CHARS = 64
MAX_TAGS = 50
Tag = Annotated[str, Field(max_length=MAX_TAG_CHARS)]
Tags = Annotated[list[Tag], Field(max_length=MAX_TAGS)]


# -- driving -----------------------------------------------------------------------------------


class DriveRequest(_In):
    driver: str = Field(description='"keyboard", "expert", "random" or "model:ID"', max_length=200)
    world: str | None = Field(
        default=None,
        max_length=200,
        description="a world of worlds/ or gen:N to load first, in one step",
    )


class ControlRequest(_In):
    action: Literal["start", "pause", "reset", "next_start"]


class RecordingStart(_In):
    operator: str | None = Field(default=None, max_length=100)
    notes: str = Field(default="", max_length=10_000)
    tags: Tags = Field(default_factory=list)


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


class Metrics(BaseModel):
    """Live figures of the server: what a slow simulation or a leak would show."""

    threads: int
    tasks: int
    rss_mb: float | None = Field(description="resident memory now; null without /proc")
    max_rss_mb: float
    real_time_factor: float | None
    viewer_updates_per_s: float
    tick_overruns: int
    tabs: int


class PosePublic(BaseModel):
    x: float
    y: float
    yaw: float = Field(description="degrees")


class ReplayPublic(BaseModel):
    """Where a replay shown in the 3D view is."""

    episode_id: int
    frame: int = Field(description="the recorded frame shown, counting from 1")
    frames: int = Field(description="the episode's recorded frames")
    t_s: float = Field(description="replayed time, seconds")
    seconds: float = Field(description="the episode's length, seconds")
    speed_mps: float = Field(description="the replayed robot's recorded ground speed")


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
    replay: ReplayPublic | None = Field(default=None, description="the replay shown, or null")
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


class WorldChoice(BaseModel):
    """A world the pages offer to choose."""

    name: str = Field(description="what to ask for: train, test, gen:101")
    world: str = Field(description="the name its state, episodes and runs carry: gen-101")
    generated: bool = Field(description="made from a seed by rdlnav.world.generate")
    starts: int = Field(description="its start poses, numbered from 0")
    description: str


class WorldGeometry(BaseModel):
    """Route, pits, holes and extent of a world, for top-down maps."""

    route: list[list[float]]
    extent: tuple[float, float, float, float]
    pits: list[dict[str, Any]]
    holes: list[dict[str, Any]]


# -- episodes and labels -----------------------------------------------------------------------


class BulkRequest(_In):
    ids: list[RowIdItem] = Field(min_length=1, max_length=10_000)
    action: BulkAction
    value: Tag | None = Field(default=None, description="the tag, or the split")


class BulkDone(BaseModel):
    changed: list[int]


class ExportRequest(_In):
    format: Literal["lerobot", "hdf5"]
    ids: list[RowIdItem] | None = Field(default=None, max_length=100_000)
    episodes: str | None = Field(default=None, max_length=500, description="a selector")


class ExportDone(BaseModel):
    path: str
    format: str
    episodes: int
    frames: int


class ReplayStarted(BaseModel):
    episode_id: int
    frames: int
    seconds: float


class GridPreview(BaseModel):
    """A frame's depth grid and its reconstruction by the newest autoencoder, if any."""

    grid: list[float]
    guide_cells: list[list[bool]]
    reconstruction: list[float] | None
    autoencoder: str | None


class ExpertTrack(BaseModel):
    command: list[float] = Field(description="the noiseless expert's command at every frame")


class EditRequest(_In):
    kind: Literal["command", "exclude", "include", "trim", "tag"]
    start: int = Field(ge=0, le=MAX_ROW_ID)
    end: int = Field(ge=0, le=MAX_ROW_ID)
    command: float | None = None
    tag: Tag | None = None
    author: str | None = Field(default=None, max_length=100)


class EditPublic(BaseModel):
    """A label edit as the labeler shows it."""

    id: int
    kind: str
    start: int
    end: int
    value: dict[str, Any]
    author: str | None
    created_at: str
    undone: bool
    dropped: bool

    @classmethod
    def of(cls, e: LabelEdit) -> EditPublic:
        """The public form of a stored edit."""
        return cls(
            id=e.id,
            kind=e.kind,
            start=e.start,
            end=e.end,
            value=e.value,
            author=e.author,
            created_at=e.created_at.isoformat(),
            undone=e.undone_at is not None,
            dropped=e.dropped,
        )


# -- controller kinds --------------------------------------------------------------------------


class KindPublic(BaseModel):
    """A controller kind as the training page lists it."""

    kind: str
    label: str
    help: str
    paper: bool = Field(description="one of the paper's three controllers; else an ablation")


# -- training jobs -----------------------------------------------------------------------------


class FindingPublic(BaseModel):
    """A warning about a training job's data or result, and what to do about it."""

    code: str = Field(description="few_frames, few_episodes, no_validation, one_sided, ...")
    message: str
    advice: str


class DataCheck(BaseModel):
    """What a training job would train on, split as it would be, and the warnings about it."""

    train_episodes: int
    val_episodes: int
    train_frames: int
    val_frames: int
    command_share: dict[str, float] = Field(
        description="share of the training frames per command (labels snapped), by degrees"
    )
    warnings: list[FindingPublic]
