"""Dependencies of the routes, as Annotated aliases, and the lookups every router shares."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path as FilePath
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Path, Query, Request
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator
from sqlalchemy import Engine
from sqlmodel import Session

from rdlnav.data import Episode
from rdlnav.jobs import LocalExecutor
from rdlnav.live import LiveSession

__all__ = [
    "MAX_ROW_ID",
    "Body",
    "DbDep",
    "EngineDep",
    "ExecutorDep",
    "FrameIndex",
    "LiveDep",
    "ModelsDirDep",
    "ReferenceDirDep",
    "RowId",
    "RowIdItem",
    "RowIdQuery",
    "Text",
    "get_episode",
    "no_nul",
]

# Ids and frame indexes are INTEGER columns, 32-bit on PostgreSQL (64 on SQLite): a larger
# number in a path or body would overflow the driver (a 500), so the API refuses it as invalid
# input instead (a 422 naming the field) on every engine.
MAX_ROW_ID = 2**31 - 1
RowId = Annotated[int, Path(ge=1, le=MAX_ROW_ID)]
FrameIndex = Annotated[int, Path(ge=0, le=MAX_ROW_ID)]
RowIdQuery = Annotated[int, Query(ge=0, le=MAX_ROW_ID)]
RowIdItem = Annotated[int, Field(ge=1, le=MAX_ROW_ID)]


def no_nul(text: str) -> str:
    """`text`, unless it holds a NUL character, which no PostgreSQL text column stores."""
    if "\x00" in text:
        raise ValueError("text may not contain a NUL character (\\x00)")
    return text


Text = Annotated[str, AfterValidator(no_nul)]  # a query parameter or field the database keeps


class Body(BaseModel):
    """A request body: an unknown field is refused, and so is text holding a NUL character."""

    model_config = ConfigDict(extra="forbid")

    @field_validator("*")
    @classmethod
    def _no_nul(cls, value: Any) -> Any:
        for text in value if isinstance(value, list) else [value]:
            if isinstance(text, str):
                no_nul(text)
        return value


def _live(request: Request) -> LiveSession:
    session: LiveSession = request.app.state.live
    if not session.alive:
        raise HTTPException(503, "the simulation is not running")
    return session


def _db(request: Request) -> Iterator[Session]:
    with Session(request.app.state.engine) as session:
        yield session


def _engine(request: Request) -> Engine:
    return request.app.state.engine


def _models_dir(request: Request) -> FilePath:
    return request.app.state.models_dir


def _reference_dir(request: Request) -> FilePath | None:
    return request.app.state.reference_dir


def _executor(request: Request) -> LocalExecutor:
    return request.app.state.executor


LiveDep = Annotated[LiveSession, Depends(_live)]
DbDep = Annotated[Session, Depends(_db)]
EngineDep = Annotated[Engine, Depends(_engine)]
ModelsDirDep = Annotated[FilePath, Depends(_models_dir)]
ReferenceDirDep = Annotated[FilePath | None, Depends(_reference_dir)]
ExecutorDep = Annotated[LocalExecutor, Depends(_executor)]


def get_episode(db: Session, episode_id: int) -> Episode:
    """The episode with that id; 404 without one."""
    ep = db.get(Episode, episode_id)
    if ep is None:
        raise HTTPException(404, f"no episode {episode_id}")
    return ep
