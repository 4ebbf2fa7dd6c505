"""Training jobs and the model registry over HTTP, with progress as server-sent events."""

from __future__ import annotations

import asyncio
import json
import re
from dataclasses import asdict
from typing import Annotated, Any, Literal

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag
from sqlmodel import Session, select

from rdlnav.api.deps import DbDep, RowId, RowIdQuery
from rdlnav.data import JOB_ACTIVE, Job, JobEvent, JobPublic
from rdlnav.evaluation import resolve_model
from rdlnav.learning import ModelError, TrainCfg, list_models, load_record, parse_selector
from rdlnav.learning.dataset import SelectorError
from rdlnav.learning.kinds import ControllerKind
from rdlnav.world import list_worlds

__all__ = ["router"]

router = APIRouter(prefix="/api")
_MODEL_ID = re.compile(r"^[A-Za-z0-9_-]{1,100}$")  # an id, never a path


class TrainRequest(BaseModel):
    """A training job; unset values take the paper's defaults (GET /api/training/defaults)."""

    model_config = ConfigDict(extra="forbid")
    kind: Literal["train"] = "train"
    controller: ControllerKind = "rdl"
    episodes: str | None = Field(
        default=None, max_length=500, description="selector, e.g. world=train,tag=demo"
    )
    autoencoder_episodes: str | None = Field(default=None, max_length=500)
    autoencoder_id: str | None = Field(default=None, max_length=100)
    seed: int = Field(default=0, ge=0, le=2**31 - 1)
    epochs: int | None = Field(default=None, ge=1, le=100_000)
    autoencoder_epochs: int | None = Field(default=None, ge=1, le=100_000)
    output_mode: Literal["snap", "continuous"] = "continuous"


class EvalRequest(BaseModel):
    """An evaluation job: the SPEC protocol on one world (see `rdlnav eval`)."""

    model_config = ConfigDict(extra="forbid")
    kind: Literal["eval"]
    model: str = Field(min_length=1, max_length=200, description="expert or a model id")
    world: str = Field(default="test", min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")
    runs: int = Field(default=5, ge=1, le=50)
    steps: int = Field(default=1800, ge=1, le=50_000)
    seed: int = Field(default=0, ge=0, le=2**31 - 1)
    mode: Literal["snap", "continuous"] | None = None
    group: str | None = Field(default=None, max_length=100)


def _job_kind(body: Any) -> str:
    kind = body.get("kind", "train") if isinstance(body, dict) else getattr(body, "kind", "train")
    return kind if kind in ("train", "eval") else "train"  # the train model names a bad kind


# A body without "kind" is a training job, as before evaluations were jobs too.
JobRequest = Annotated[
    Annotated[TrainRequest, Tag("train")] | Annotated[EvalRequest, Tag("eval")],
    Discriminator(_job_kind),
]


@router.get("/training/defaults")
def training_defaults() -> dict[str, Any]:
    return asdict(TrainCfg())


@router.post("/jobs", status_code=201)
def create_job(body: JobRequest, request: Request) -> JobPublic:
    if isinstance(body, EvalRequest):
        return _create_eval_job(body, request)
    for name in ("episodes", "autoencoder_episodes"):
        try:
            parse_selector(getattr(body, name))
        except SelectorError as e:
            raise HTTPException(422, f"{name}: {e}") from None
    if body.autoencoder_id:
        try:
            load_record(body.autoencoder_id, request.app.state.models_dir)
        except ModelError as e:
            raise HTTPException(422, f"autoencoder_id: {e}") from None
    job = request.app.state.executor.submit(kind=body.kind, params=body.model_dump())
    return JobPublic.model_validate(job, from_attributes=True)


def _create_eval_job(body: EvalRequest, request: Request) -> JobPublic:
    live_world = request.app.state.live.world  # the served world counts even outside worlds/
    if live_world is not None and live_world.spec.name == body.world and live_world.path:
        world = str(live_world.path)
    elif body.world in list_worlds():
        world = body.world
    else:
        raise HTTPException(422, f"world: no world named {body.world!r}; known: {list_worlds()}")
    if body.model != "expert" and not _MODEL_ID.match(body.model):
        raise HTTPException(422, f"model: expected expert or a model id, got {body.model!r}")
    try:
        resolve_model(body.model, request.app.state.models_dir)
    except ModelError as e:
        raise HTTPException(422, f"model: {e}") from None
    params = body.model_dump() | {"world_path": world}
    job = request.app.state.executor.submit(kind="eval", params=params)
    return JobPublic.model_validate(job, from_attributes=True)


@router.get("/jobs")
def list_jobs(db: DbDep, limit: int = 100) -> list[JobPublic]:
    rows = db.exec(select(Job).order_by(Job.id.desc()).limit(min(max(limit, 1), 500))).all()  # type: ignore[union-attr]
    return [JobPublic.model_validate(j, from_attributes=True) for j in rows]


def _job(db: Session, job_id: int) -> Job:
    job = db.get(Job, job_id)
    if job is None:
        raise HTTPException(404, f"no job {job_id}")
    return job


@router.get("/jobs/{job_id}")
def get_job(job_id: RowId, db: DbDep) -> JobPublic:
    return JobPublic.model_validate(_job(db, job_id), from_attributes=True)


@router.post("/jobs/{job_id}/cancel")
def cancel_job(job_id: RowId, db: DbDep, request: Request) -> JobPublic:
    job = _job(db, job_id)
    if job.status not in JOB_ACTIVE:
        raise HTTPException(409, f"job {job_id} is already {job.status}")
    request.app.state.executor.cancel(job_id)
    db.refresh(job)
    return JobPublic.model_validate(job, from_attributes=True)


@router.get("/jobs/{job_id}/events")
async def job_events(job_id: RowId, request: Request, after: RowIdQuery = 0) -> StreamingResponse:
    """Server-sent events: every progress/log event, then the job's final state."""
    engine = request.app.state.engine
    with Session(engine) as db:
        _job(db, job_id)

    async def stream():  # noqa: ANN202
        last = after
        while True:
            with Session(engine) as db:
                events = db.exec(
                    select(JobEvent)
                    .where(JobEvent.job_id == job_id, JobEvent.id > last)
                    .order_by(JobEvent.id)
                ).all()  # type: ignore[arg-type]
                job = db.get(Job, job_id)
                assert job is not None
                state = JobPublic.model_validate(job, from_attributes=True).model_dump(mode="json")
            for ev in events:
                last = ev.id
                yield f"id: {ev.id}\nevent: progress\ndata: {json.dumps(ev.data | {'t': ev.t})}\n\n"
            yield f"event: job\ndata: {json.dumps(state)}\n\n"
            if state["status"] not in JOB_ACTIVE or await request.is_disconnected():
                return
            await asyncio.sleep(0.5)

    return StreamingResponse(
        stream(), media_type="text/event-stream", headers={"Cache-Control": "no-cache"}
    )


@router.get("/models")
def models(request: Request, kind: str | None = None) -> list[dict[str, Any]]:
    return [asdict(r) for r in list_models(request.app.state.models_dir, kind)]


@router.get("/models/{model_id}")
def model(model_id: str, request: Request) -> dict[str, Any]:
    try:
        return asdict(load_record(model_id, request.app.state.models_dir))
    except ModelError as e:
        raise HTTPException(404, str(e)) from None
