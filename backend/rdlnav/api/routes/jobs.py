"""Jobs (training, evaluation, collection with the expert, DAgger): submit, list, cancel, follow as
server-sent events; the data check of a training job before it starts."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from dataclasses import asdict
from pathlib import Path
from typing import Annotated, Any, Literal

from fastapi import APIRouter, HTTPException, Query, Request
from fastapi.responses import StreamingResponse
from pydantic import Discriminator, Field
from pydantic import Tag as PickTag
from sqlalchemy import Engine
from sqlmodel import Session

from rdlnav.api.deps import (
    Body,
    DbDep,
    EngineDep,
    ExecutorDep,
    ModelsDirDep,
    RowId,
    RowIdQuery,
    Text,
)
from rdlnav.api.routes.worlds import world_file
from rdlnav.api.schemas import DataCheck, Tag
from rdlnav.control import OutputMode
from rdlnav.data import JOB_ACTIVE, Job, JobPublic, queries
from rdlnav.evaluation import resolve_model
from rdlnav.evaluation.evaluate import MAX_STARTS, MAX_WORLDS
from rdlnav.jobs.collect import CollectCfg, Label
from rdlnav.learning import ModelError, load_record, parse_selector
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.dagger import DaggerCfg
from rdlnav.learning.dagger import Mode as DaggerMode
from rdlnav.learning.dataset import SelectorError
from rdlnav.learning.kinds import ControllerKind
from rdlnav.learning.training import check_training_data
from rdlnav.live import LiveSession

__all__ = ["router"]

router = APIRouter(prefix="/api")
_DEFAULTS = TrainCfg()
_COLLECT = CollectCfg()
_DAGGER = DaggerCfg(controller=_DEFAULTS.controller)
_MAX_FRAMES = 200_000  # a collect job's frames: about an hour of simulation at full speed
# A world of worlds/ (train, test) or a generated one (gen:101); never a path.
WorldName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:-]+$")]
StartPose = Annotated[int, Field(ge=0, le=10_000)]


class TrainRequest(Body):
    """A training job; unset values take the paper's defaults (GET /api/training/defaults)."""

    kind: Literal["train"] = "train"
    controller: ControllerKind = _DEFAULTS.controller
    episodes: str | None = Field(
        default=None, max_length=500, description="selector, e.g. world=train,tag=demo"
    )
    autoencoder_episodes: str | None = Field(default=None, max_length=500)
    autoencoder_id: str | None = Field(default=None, max_length=100)
    seed: int = Field(default=_DEFAULTS.seed, ge=0, le=2**31 - 1)
    epochs: int | None = Field(default=None, ge=1, le=100_000)
    autoencoder_epochs: int | None = Field(default=None, ge=1, le=100_000)
    output_mode: OutputMode = _DEFAULTS.output_mode


class EvalRequest(Body):
    """An evaluation job: the paper's protocol on one world or several (see `rdlnav eval`)."""

    kind: Literal["eval"]
    model: str = Field(min_length=1, max_length=200, description="expert or a model id")
    world: WorldName = "test"
    worlds: list[WorldName] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_WORLDS,
        description="several worlds, the runs on each (replaces world)",
    )
    starts: list[StartPose] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_STARTS,
        description="start poses: one run from each on every world (replaces runs)",
    )
    runs: int = Field(default=5, ge=1, le=50)
    steps: int = Field(default=1800, ge=1, le=50_000)
    seed: int = Field(default=0, ge=0, le=2**31 - 1)
    mode: OutputMode | None = None
    group: str | None = Field(default=None, max_length=100)


class CollectRequest(Body):
    """A collect job: the noisy expert drives headless and is recorded (`rdlnav collect`)."""

    kind: Literal["collect"]
    frames: int = Field(default=_COLLECT.frames, ge=1, le=_MAX_FRAMES)
    noise: float = Field(default=_COLLECT.noise, ge=0.0, le=1.0, allow_inf_nan=False)
    world: WorldName = _COLLECT.world
    tag: Tag | None = _COLLECT.tag
    label: Label = _COLLECT.label
    episode_frames: int | None = Field(default=_COLLECT.episode_frames, ge=1, le=_MAX_FRAMES)
    seed: int = Field(default=_COLLECT.seed, ge=0, le=2**31 - 1)
    start: int = Field(default=_COLLECT.start, ge=0, le=10_000)


class DaggerRequest(Body):
    """A DAgger job: the model drives watched by the expert, is retrained on the takeovers and
    validated on the Train world, round by round (`rdlnav dagger`)."""

    kind: Literal["dagger"]
    controller: ControllerKind = _DEFAULTS.controller
    rounds: int = Field(default=_DAGGER.rounds, ge=1, le=10)
    frames_per_round: int = Field(default=_DAGGER.frames_per_round, ge=1, le=_MAX_FRAMES)
    mode: DaggerMode = _DAGGER.mode
    seed: int = Field(default=_DAGGER.seed, ge=0, le=2**31 - 1)
    world: WorldName = _DAGGER.world
    more_worlds: list[WorldName] = Field(
        default_factory=list,
        max_length=MAX_WORLDS,
        description="drive worlds beyond world: round r drives the r-th of [world, ...] in turn",
    )
    val_worlds: list[WorldName] = Field(
        default_factory=list,
        max_length=MAX_WORLDS,
        description="the worlds every round is validated on (empty: world)",
    )
    val_starts: list[StartPose] = Field(
        default_factory=lambda: list(_DAGGER.val_starts),
        min_length=1,
        max_length=MAX_STARTS,
        description="validation start poses: one run from each on every validation world",
    )
    episode_steps: int = Field(default=_DAGGER.episode_steps, ge=1, le=_MAX_FRAMES)
    epochs: int | None = Field(default=None, ge=1, le=100_000)
    val_steps: int = Field(default=_DAGGER.val_steps, ge=1, le=50_000)
    base_model: str | None = Field(default=None, max_length=200)
    demos: str = Field(default="tag=demo", min_length=1, max_length=500)


def _job_kind(body: Any) -> str:
    kind = body.get("kind", "train") if isinstance(body, dict) else getattr(body, "kind", "train")
    known = ("train", "eval", "collect", "dagger")
    return kind if kind in known else "train"  # train names a bad kind


# A body without "kind" is a training job.
JobRequest = Annotated[
    Annotated[TrainRequest, PickTag("train")]
    | Annotated[EvalRequest, PickTag("eval")]
    | Annotated[CollectRequest, PickTag("collect")]
    | Annotated[DaggerRequest, PickTag("dagger")],
    Discriminator(_job_kind),
]


@router.get("/training/defaults")
def training_defaults() -> dict[str, Any]:
    """The training configuration a job gets for every value it leaves unset."""
    return asdict(TrainCfg())


@router.get("/training/check")
def training_check(
    engine: EngineDep,
    controller: ControllerKind = _DEFAULTS.controller,
    episodes: Annotated[Text | None, Query(max_length=500)] = None,
) -> DataCheck:
    """What a training job of `controller` on `episodes` would train on, split as it would be,
    and the warnings about its data (too few frames or validation episodes, one-sided)."""
    try:
        parse_selector(episodes)
    except SelectorError as e:
        raise HTTPException(422, f"episodes: {e}") from None
    cfg = TrainCfg.from_params({"controller": controller, "episodes": episodes})
    return DataCheck.model_validate(check_training_data(cfg, engine=engine))


@router.get("/collect/defaults")
def collect_defaults() -> dict[str, Any]:
    """The values a collect job gets for every one it leaves unset: the paper's data set size,
    with the noise and labels that record recoveries."""
    return _COLLECT.as_dict()


@router.post("/jobs", status_code=201)
def create_job(
    body: JobRequest, request: Request, executor: ExecutorDep, models_dir: ModelsDirDep
) -> JobPublic:
    """Queue a training job, or (with "kind": "eval" or "collect") an evaluation job or a
    collection of demonstrations with the expert."""
    live: LiveSession = request.app.state.live
    if isinstance(body, EvalRequest):
        params = _eval_params(body, live, models_dir)
        job = executor.submit(kind="eval", params=params)
        return JobPublic.model_validate(job, from_attributes=True)
    if isinstance(body, CollectRequest):
        params = body.model_dump() | {"world_path": _world_path(body.world, live)}
        job = executor.submit(kind="collect", params=params)
        return JobPublic.model_validate(job, from_attributes=True)
    if isinstance(body, DaggerRequest):
        job = executor.submit(kind="dagger", params=_dagger_params(body, live, models_dir))
        return JobPublic.model_validate(job, from_attributes=True)
    for name in ("episodes", "autoencoder_episodes"):
        try:
            parse_selector(getattr(body, name))
        except SelectorError as e:
            raise HTTPException(422, f"{name}: {e}") from None
    if body.autoencoder_id:
        try:
            load_record(body.autoencoder_id, models_dir, allow_paths=False)
        except ModelError as e:
            raise HTTPException(422, f"autoencoder_id: {e}") from None
    params = body.model_dump()
    try:
        TrainCfg.from_params(params)  # the worker builds its config from these same params
    except ValueError as e:
        raise HTTPException(422, str(e)) from None
    job = executor.submit(kind=body.kind, params=params)
    return JobPublic.model_validate(job, from_attributes=True)


def _world_path(name: str, live: LiveSession) -> str:
    """The world a job runs on: a world of worlds/ or gen:N, or the file of one the server
    loaded itself (the served world counts even outside worlds/); else a 422 naming it."""
    return world_file(name, live)


def _dagger_params(body: DaggerRequest, live: LiveSession, models_dir: Path) -> dict[str, Any]:
    """A DAgger job's parameters, with the world file it drives; 422 names a bad field."""
    try:
        parse_selector(body.demos)
    except SelectorError as e:
        raise HTTPException(422, f"demos: {e}") from None
    if body.base_model:
        try:
            record = load_record(body.base_model, models_dir, allow_paths=False)
        except ModelError as e:
            raise HTTPException(422, f"base_model: {e}") from None
        if record.kind != body.controller:
            raise HTTPException(
                422, f"base_model: {record.id} is a {record.kind}, not a {body.controller}"
            )
    return body.model_dump() | {
        "world_path": _world_path(body.world, live),
        "more_world_paths": [_world_path(name, live) for name in body.more_worlds],
        "val_world_paths": [_world_path(name, live) for name in body.val_worlds],
    }


@router.get("/dagger/defaults")
def dagger_defaults() -> dict[str, Any]:
    """The values a DAgger job gets for every one it leaves unset."""
    return _DAGGER.as_dict()


def _eval_params(body: EvalRequest, live: LiveSession, models_dir: Path) -> dict[str, Any]:
    """An evaluation job's parameters, with the world files it runs on (`world_paths`, one for
    each of `worlds`, else for `world`); 422 names a bad field."""
    names = body.worlds or [body.world]
    paths = [_world_path(name, live) for name in names]
    if len(set(paths)) < len(paths):  # gen:101 and gen-101 name one world
        raise HTTPException(422, f"worlds: a world is named twice: {', '.join(names)}")
    try:
        if body.model != "expert":
            load_record(body.model, models_dir, allow_paths=False)  # an id of models_dir only
        resolve_model(body.model, models_dir)
    except ModelError as e:
        raise HTTPException(422, f"model: {e}") from None
    return body.model_dump() | {"world_paths": paths}


@router.get("/jobs")
def list_jobs(db: DbDep, limit: int = 100) -> list[JobPublic]:
    """The newest jobs (at most `limit`, 1 to 500), newest first."""
    rows = queries.list_jobs(session=db, limit=min(max(limit, 1), 500))
    return [JobPublic.model_validate(j, from_attributes=True) for j in rows]


def _job(db: Session, job_id: int) -> Job:
    job = db.get(Job, job_id)
    if job is None:
        raise HTTPException(404, f"no job {job_id}")
    return job


@router.get("/jobs/{job_id}")
def get_job(job_id: RowId, db: DbDep) -> JobPublic:
    """One job: status, phase, progress, time left, metrics, result or error."""
    return JobPublic.model_validate(_job(db, job_id), from_attributes=True)


@router.post("/jobs/{job_id}/cancel")
def cancel_job(job_id: RowId, db: DbDep, executor: ExecutorDep) -> JobPublic:
    """Ask a queued or running job to stop."""
    job = _job(db, job_id)
    if job.status not in JOB_ACTIVE:
        raise HTTPException(409, f"job {job_id} is already {job.status}")
    executor.cancel(job_id)
    db.refresh(job)
    return JobPublic.model_validate(job, from_attributes=True)


@router.get("/jobs/{job_id}/events")
async def job_events(
    job_id: RowId, request: Request, engine: EngineDep, after: RowIdQuery = 0
) -> StreamingResponse:
    """Server-sent events: every progress/log event, then the job's final state."""
    with Session(engine) as db:
        _job(db, job_id)
    return StreamingResponse(
        _events(engine, job_id, after, request),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache"},
    )


async def _events(engine: Engine, job_id: int, after: int, request: Request) -> AsyncIterator[str]:
    """Each new event as it comes and the job's state, twice a second until the job ends."""
    last = after
    while True:
        with Session(engine) as db:
            events = queries.job_events(session=db, job_id=job_id, after=last)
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
