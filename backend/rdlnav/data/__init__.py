"""Data: SQLModel tables, database engines and the recorder."""

from rdlnav.data.db import (
    StorageError,
    driver_words,
    make_engine,
    mark_interrupted,
    refused_write,
    sqlite_url,
)
from rdlnav.data.recorder import Recorder, RecorderCfg, RecorderError, delete_episode, encode_frame
from rdlnav.data.tables import (
    JOB_ACTIVE,
    Episode,
    EpisodeBase,
    EpisodePublic,
    EpisodeStatus,
    Frame,
    Job,
    JobEvent,
    JobPublic,
    JobStatus,
    LabelEdit,
)

__all__ = [
    "JOB_ACTIVE",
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
    "Recorder",
    "RecorderCfg",
    "RecorderError",
    "StorageError",
    "delete_episode",
    "driver_words",
    "encode_frame",
    "make_engine",
    "mark_interrupted",
    "refused_write",
    "sqlite_url",
]
