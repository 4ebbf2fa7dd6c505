"""Dependencies of the routes, as Annotated aliases."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from sqlmodel import Session

from rdlnav.live import LiveSession

__all__ = ["DbDep", "LiveDep"]


def _live(request: Request) -> LiveSession:
    session: LiveSession = request.app.state.live
    if not session.alive:
        raise HTTPException(503, "the simulation is not running")
    return session


def _db(request: Request) -> Iterator[Session]:
    with Session(request.app.state.engine) as session:
        yield session


LiveDep = Annotated[LiveSession, Depends(_live)]
DbDep = Annotated[Session, Depends(_db)]
