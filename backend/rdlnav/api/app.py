"""The FastAPI app: the lifespan builds the simulation, the 3D view and the tab hub."""

from __future__ import annotations

import contextlib
import io
import logging
import math
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import viser
from fastapi import FastAPI, Request, WebSocket
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import DBAPIError, OperationalError

from rdlnav._net import free_port
from rdlnav.api import viser_proxy
from rdlnav.api.auth import TokenGate
from rdlnav.api.limits import BodyLimit
from rdlnav.api.routes import (
    drive,
    episodes,
    evaluations,
    frames,
    health,
    jobs,
    kinds,
    labels,
    models,
    worlds,
)
from rdlnav.api.security import SameOriginGuard
from rdlnav.api.ws import ClientHub
from rdlnav.data import (
    StorageError,
    driver_words,
    make_engine,
    mark_interrupted,
    refused_write,
)
from rdlnav.jobs import LocalExecutor, mark_interrupted_jobs
from rdlnav.learning.shipped import install_shipped
from rdlnav.live import LiveCfg, LiveSession
from rdlnav.settings import DEADMAN_S, PROJECT_ROOT, get_settings
from rdlnav.viewer import ViewerStreamer

__all__ = ["AppCfg", "create_app"]

log = logging.getLogger(__name__)
FRONTEND = PROJECT_ROOT / "frontend"
_ROUTERS = (health, drive, worlds, episodes, frames, labels, jobs, models, kinds, evaluations)
_PAGES = {"/": "index.html", "/label": "label.html", "/train": "train.html", "/eval": "eval.html"}


@dataclass(frozen=True, kw_only=True)
class AppCfg:
    """What `rdlnav serve` configures."""

    world: str = "train"
    db: str | Path
    viser_port: int = 0
    models_dir: Path | None = None
    live: LiveCfg | None = None
    token: str | None = None  # with a token, every route and WebSocket requires it (auth.py)
    # Host names the server answers to besides loopback ones ("*": any); see security.py.
    allowed_hosts: tuple[str, ...] = ()
    # Models that come with the project, copied into the models folder at start (serve: yes).
    shipped_dir: Path | None = None
    # The shipped reproduction that the evaluation page shows as its reference (serve: yes).
    reference_dir: Path | None = None
    # How long the driving tab may be silent before keyboard driving stops (ws.py).
    deadman_s: float = DEADMAN_S


def create_app(cfg: AppCfg) -> FastAPI:
    """The web app; nothing starts until the lifespan runs."""

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        _start(app, cfg)
        try:
            yield
        finally:
            await _stop(app)

    app = FastAPI(
        title="rdlnav",
        version="0.1.0",
        lifespan=lifespan,
        description="Drive, record, label, train and evaluate the RDL off-road navigator.",
    )
    app.add_middleware(BodyLimit)
    if cfg.token:  # added late, so it runs early: nothing unauthenticated is even read
        app.add_middleware(TokenGate, token=cfg.token)
    # Added last, so it runs first: a foreign page or host is refused before anything else.
    app.add_middleware(SameOriginGuard, allowed_hosts=cfg.allowed_hosts)
    for resource in _ROUTERS:
        app.include_router(resource.router)
    app.include_router(viser_proxy.router)
    app.add_exception_handler(DBAPIError, _database_error)  # type: ignore[arg-type]
    app.add_exception_handler(RequestValidationError, _invalid_request)  # type: ignore[arg-type]
    app.add_api_websocket_route("/ws", _teleop)
    for path, page in _PAGES.items():
        app.add_api_route(path, _page(page), include_in_schema=False)
    app.mount("/static", StaticFiles(directory=FRONTEND), name="static")
    return app


def _start(app: FastAPI, cfg: AppCfg) -> None:
    """Open the database, start the job executor, viser, the live session and its viewers."""
    engine = make_engine(cfg.db)
    interrupted = mark_interrupted(engine)
    if interrupted:
        log.warning("episodes left recording by a dead process marked interrupted: %s", interrupted)
    models_dir = cfg.models_dir or get_settings().models_dir
    if cfg.shipped_dir is not None:
        install_shipped(models_dir, cfg.shipped_dir)
    stale = mark_interrupted_jobs(engine)
    if stale:
        log.warning("jobs left running by a stopped server marked interrupted: %s", stale)
    db_url = engine.url.render_as_string(hide_password=False)  # workers connect too
    executor = LocalExecutor(engine, db_url=db_url, models_dir=models_dir)
    executor.start()
    viser_port = cfg.viser_port or free_port()
    with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own (internal) URL
        server = viser.ViserServer(host="127.0.0.1", port=viser_port, verbose=False)
    live = LiveSession(cfg.live or LiveCfg(world=cfg.world), engine=engine, models_dir=models_dir)
    live.start()
    streamer = ViewerStreamer(server, live)
    streamer.start()
    hub = ClientHub(live, deadman_s=cfg.deadman_s)
    hub.start()
    app.state.engine, app.state.live, app.state.hub = engine, live, hub
    app.state.viser, app.state.viser_port, app.state.streamer = server, viser_port, streamer
    app.state.executor, app.state.models_dir = executor, models_dir
    app.state.reference_dir = cfg.reference_dir


async def _stop(app: FastAPI) -> None:
    """Stop what `_start` started, the tabs first and the database last."""
    s = app.state
    await s.hub.stop()
    s.executor.stop()
    s.streamer.stop()
    s.live.stop()
    with contextlib.redirect_stdout(io.StringIO()):
        s.viser.stop()
    s.engine.dispose()


async def _database_error(request: Request, exc: DBAPIError) -> JSONResponse:
    """A write that storage refused is 507 with the driver's words, a database that cannot be
    reached 503; any other database error is a bug and stays a 500."""
    if (words := refused_write(exc)) is not None:
        refusal = StorageError(words)
        log.error("%s %s: %s", request.method, request.url.path, refusal)
        return JSONResponse({"detail": str(refusal)}, status_code=507)
    if isinstance(exc, OperationalError):
        detail = f"the database is unavailable: {driver_words(exc)}"
        log.error("%s %s: %s", request.method, request.url.path, detail)
        return JSONResponse({"detail": detail}, status_code=503)
    raise exc


async def _invalid_request(request: Request, exc: RequestValidationError) -> JSONResponse:
    """422 naming each invalid field and the value it got, a NaN or infinite one as a string
    ("NaN", "Infinity"), since JSON has no such numbers."""
    return JSONResponse({"detail": _finite(jsonable_encoder(exc.errors()))}, status_code=422)


_NON_FINITE = {math.inf: "Infinity", -math.inf: "-Infinity"}


def _finite(tree: Any) -> Any:
    """`tree` (plain JSON values, changed in place) with every NaN or infinite number written
    as a string. Walks without recursion: an input may nest as deep as the JSON parser goes."""
    root = [tree]
    todo: list[dict[Any, Any] | list[Any]] = [root]
    while todo:
        node = todo.pop()
        for k in list(node) if isinstance(node, dict) else range(len(node)):
            v = node[k]
            if isinstance(v, dict | list):
                todo.append(v)
            elif isinstance(v, float) and not math.isfinite(v):
                node[k] = _NON_FINITE.get(v, "NaN")
    return root[0]


async def _teleop(ws: WebSocket) -> None:
    await ws.app.state.hub.serve(ws)


def _page(name: str) -> Callable[[], FileResponse]:
    """The route that serves one page of frontend/."""

    def page() -> FileResponse:
        return FileResponse(FRONTEND / name)

    page.__name__ = name.removesuffix(".html") + "_page"
    return page
