"""SQLModel tables of the recorder: episodes and their frames."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Literal

from sqlalchemy import JSON, Column, LargeBinary, UniqueConstraint
from sqlmodel import Field, SQLModel

__all__ = [
    "Episode",
    "EpisodeBase",
    "EpisodePublic",
    "EpisodeStatus",
    "Frame",
    "Job",
    "JobEvent",
    "JobPublic",
    "JobStatus",
    "LabelEdit",
]

EpisodeStatus = Literal["recording", "complete", "interrupted"]
JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]
JOB_ACTIVE = ("queued", "running")


def _now() -> datetime:
    return datetime.now(UTC)


class EpisodeBase(SQLModel):
    """What describes an episode (a recorded drive)."""

    world: str = Field(index=True)
    driver: str
    operator: str | None = None
    control_period_s: float
    notes: str = ""
    tags: list[str] = Field(default_factory=list, sa_column=Column(JSON, nullable=False))
    split: str | None = Field(default=None, index=True)


class Episode(EpisodeBase, table=True):
    """An episode row; `status` is recording until the recorder closes it."""

    id: int | None = Field(default=None, primary_key=True)
    status: str = Field(default="recording", index=True)
    started_at: datetime = Field(default_factory=_now)
    ended_at: datetime | None = None
    frames: int = 0
    color_format: str = "jpeg"
    writer_pid: int | None = None
    writer_host: str | None = None
    deleted_at: datetime | None = None


class EpisodePublic(EpisodeBase):
    """An episode as the API returns it."""

    id: int
    status: str
    started_at: datetime
    ended_at: datetime | None
    frames: int


class Frame(SQLModel, table=True):
    """One control step. Arrays are little-endian float32 bytes unless noted.

    command: the label (the command the driver chose). applied: the command the robot executed,
    when it differs (a noisy expert recording its clean intention); null means the same.

    depth_png: 16-bit PNG, millimetres (0 = no return). color: JPEG or PNG (episode.color_format).
    qpos, qvel: float64. imu: gyro(3), acc(3), quat(4). grid: the 96 depth-grid values.
    expert: the 4 expert features. guide_cells: 48 bytes, 1 where the guideline was detected.
    """

    __table_args__ = (UniqueConstraint("episode_id", "index"),)

    id: int | None = Field(default=None, primary_key=True)
    episode_id: int = Field(foreign_key="episode.id", index=True)
    index: int
    t: float
    command: float
    applied: float | None = None
    x: float
    y: float
    z: float
    yaw_deg: float
    roll_deg: float
    pitch_deg: float
    speed_mps: float
    wall_distance_m: float
    route_s: float
    reset: bool = False
    no_visible_trajectory: bool = False
    lost_trajectory: bool = False
    falling: bool = False
    too_near_wall: bool = False
    too_far_wall: bool = False
    qpos: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    qvel: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    imu: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    grid: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    expert: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    guide_cells: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    depth_png: bytes = Field(sa_column=Column(LargeBinary, nullable=False))
    color: bytes = Field(sa_column=Column(LargeBinary, nullable=False))


class JobBase(SQLModel):
    """A training (later also evaluation) job run by a worker process."""

    kind: str = Field(index=True)
    params: dict = Field(default_factory=dict, sa_column=Column(JSON, nullable=False))


class Job(JobBase, table=True):
    """A job row: its state, progress and outcome; written by the worker, read by the API."""

    id: int | None = Field(default=None, primary_key=True)
    status: str = Field(default="queued", index=True)
    phase: str | None = None
    progress: float = 0.0
    eta_s: float | None = None
    metrics: dict | None = Field(default=None, sa_column=Column(JSON))
    result: dict | None = Field(default=None, sa_column=Column(JSON))
    error: str | None = None
    cancel_requested: bool = False
    pid: int | None = None
    created_at: datetime = Field(default_factory=_now)
    started_at: datetime | None = None
    finished_at: datetime | None = None


class JobPublic(JobBase):
    """A job as the API returns it."""

    id: int
    status: str
    phase: str | None
    progress: float
    eta_s: float | None
    metrics: dict | None
    result: dict | None
    error: str | None
    pid: int | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class JobEvent(SQLModel, table=True):
    """One progress or log line of a job, in order (the loss curves are made of these)."""

    id: int | None = Field(default=None, primary_key=True)
    job_id: int = Field(foreign_key="job.id", index=True)
    t: float
    data: dict = Field(default_factory=dict, sa_column=Column(JSON, nullable=False))


class LabelEdit(SQLModel, table=True):
    """One non-destructive edit of an episode's labels; recorded frames never change.

    kind: "command" (value: the new command for frames start..end), "exclude" / "include"
    (frames start..end left out of / put back into training), "trim" (value: {"start", "end"},
    the frames kept), "tag" (value: a segment tag for start..end). Undo sets `undone_at`; a new
    edit after an undo drops the undone ones (`dropped`), as in any editor.
    """

    id: int | None = Field(default=None, primary_key=True)
    episode_id: int = Field(foreign_key="episode.id", index=True)
    kind: str
    start: int
    end: int
    value: dict = Field(default_factory=dict, sa_column=Column(JSON, nullable=False))
    author: str | None = None
    created_at: datetime = Field(default_factory=_now)
    undone_at: datetime | None = None
    dropped: bool = False
