"""The FastAPI app: the lifespan builds the simulation, the 3D view and the tab hub."""

from __future__ import annotations

import contextlib
import io
import logging
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path

import viser
from fastapi import FastAPI, Request, WebSocket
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
from rdlnav.api.ws import ClientHub
from rdlnav.data import (
    StorageError,
    driver_words,
    make_engine,
    mark_interrupted,
    refused_write,
)
from rdlnav.jobs import LocalExecutor, mark_interrupted_jobs
from rdlnav.live import LiveCfg, LiveSession
from rdlnav.settings import PROJECT_ROOT, get_settings
from rdlnav.viewer import ViewerStreamer

__all__ = ["AppCfg", "create_app"]

log = logging.getLogger(__name__)
FRONTEND = PROJECT_ROOT / "frontend"


@dataclass(frozen=True, kw_only=True)
class AppCfg:
    """What `rdlnav serve` configures."""

    world: str = "train"
    db: str | Path
    viser_port: int = 0
    models_dir: Path | None = None
    live: LiveCfg | None = None
    token: str | None = None  # with a token, every route and WebSocket requires it (auth.py)


def create_app(cfg: AppCfg) -> FastAPI:
    """The web app; nothing starts until the lifespan runs."""

    @asynccontextmanager
    async def lifespan(app: FastAPI):  # noqa: ANN202
        engine = make_engine(cfg.db)
        interrupted = mark_interrupted(engine)
        if interrupted:
            log.warning(
                "episodes left recording by a dead process marked interrupted: %s", interrupted
            )
        models_dir = cfg.models_dir or get_settings().models_dir
        stale = mark_interrupted_jobs(engine)
        if stale:
            log.warning("jobs left running by a stopped server marked interrupted: %s", stale)
        db_url = engine.url.render_as_string(hide_password=False)  # workers connect too
        executor = LocalExecutor(engine, db_url=db_url, models_dir=models_dir)
        executor.start()
        viser_port = cfg.viser_port or free_port()
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own (internal) URL
            server = viser.ViserServer(host="127.0.0.1", port=viser_port, verbose=False)
        live = LiveSession(
            cfg.live or LiveCfg(world=cfg.world), engine=engine, models_dir=models_dir
        )
        live.start()
        streamer = ViewerStreamer(server, live)
        streamer.start()
        hub = ClientHub(live)
        hub.start()
        app.state.engine, app.state.live, app.state.hub = engine, live, hub
        app.state.viser, app.state.viser_port, app.state.streamer = server, viser_port, streamer
        app.state.executor, app.state.models_dir = executor, models_dir
        try:
            yield
        finally:
            await hub.stop()
            executor.stop()
            streamer.stop()
            live.stop()
            with contextlib.redirect_stdout(io.StringIO()):
                server.stop()
            engine.dispose()

    app = FastAPI(
        title="rdlnav",
        version="0.1.0",
        lifespan=lifespan,
        description="Drive, record, label, train and evaluate the RDL off-road navigator.",
    )
    app.add_middleware(BodyLimit)
    if cfg.token:  # added last, so it runs first: nothing unauthenticated is even read
        app.add_middleware(TokenGate, token=cfg.token)
    for resource in (health, drive, worlds, episodes, frames, labels, jobs, models, kinds):
        app.include_router(resource.router)
    app.include_router(evaluations.router)
    app.include_router(viser_proxy.router)

    @app.exception_handler(DBAPIError)
    async def database_error(request: Request, exc: DBAPIError) -> JSONResponse:
        """A write that storage refused is 507 with the driver's words, a database that cannot
        be reached 503; any other database error is a bug and stays a 500."""
        if (words := refused_write(exc)) is not None:
            refusal = StorageError(words)
            log.error("%s %s: %s", request.method, request.url.path, refusal)
            return JSONResponse({"detail": str(refusal)}, status_code=507)
        if isinstance(exc, OperationalError):
            detail = f"the database is unavailable: {driver_words(exc)}"
            log.error("%s %s: %s", request.method, request.url.path, detail)
            return JSONResponse({"detail": detail}, status_code=503)
        raise exc

    @app.websocket("/ws")
    async def teleop(ws: WebSocket) -> None:
        await ws.app.state.hub.serve(ws)

    @app.get("/", include_in_schema=False)
    def index() -> FileResponse:
        return FileResponse(FRONTEND / "index.html")

    @app.get("/label", include_in_schema=False)
    def label_page() -> FileResponse:
        return FileResponse(FRONTEND / "label.html")

    @app.get("/train", include_in_schema=False)
    def train_page() -> FileResponse:
        return FileResponse(FRONTEND / "train.html")

    @app.get("/eval", include_in_schema=False)
    def eval_page() -> FileResponse:
        return FileResponse(FRONTEND / "eval.html")

    app.mount("/static", StaticFiles(directory=FRONTEND), name="static")
    return app
