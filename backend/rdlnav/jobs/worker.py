"""The worker side of a job: runs in its own process, reports through the job's rows."""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import Engine
from sqlmodel import Session

from rdlnav.data import Job, JobEvent, make_engine

__all__ = ["worker_main"]

# The autoencoder's share of the progress bar when a job trains one: RDL on the paper's 5,640
# frames spent 12 s of 50 on it (150 epochs) and the rest on the Elman layer's 600.
_AE_SHARE = 0.25


class _Reporter:
    """Turns a job's progress into JobEvent rows, progress and time left.

    Time left is the rest of the bar at the rate of the current phase: a phase that started
    late (data loading, the worker's start) or runs faster than the last one does not count.
    """

    def __init__(self, engine: Engine, job_id: int) -> None:
        self.engine, self.job_id = engine, job_id
        self.t0 = time.monotonic()
        self.ae_trained = False
        self.last_cancel_check = 0.0
        self.cancel = False
        self.phase: str | None = None
        self.phase_t0 = self.t0
        self.phase_p0 = 0.0  # the bar's position when the phase began
        self.done = 0.0

    def __call__(self, event: dict[str, Any]) -> None:
        """Store one event and advance the job's progress by it."""
        now = time.monotonic()
        with Session(self.engine) as s:
            s.add(JobEvent(job_id=self.job_id, t=round(now - self.t0, 3), data=event))
            job = s.get(Job, self.job_id)
            assert job is not None
            self._enter(event.get("phase"), now)
            overall = self._overall(event)
            if overall is not None:
                self._advance(job, overall, now)
            job.phase = self.phase or job.phase
            s.add(job)
            s.commit()

    def frames(self, done: int, total: int) -> None:
        """A collect job's progress: frames recorded of the total (no event row). Frame 0 is
        the start of the drive, once the world is built: the phase's rate counts from there."""
        now = time.monotonic()
        with Session(self.engine) as s:
            job = s.get(Job, self.job_id)
            assert job is not None
            self._enter("collect", now)
            if done == 0:
                self.phase_t0 = now
            self._advance(job, done / max(total, 1), now)
            job.phase = "collect"
            s.add(job)
            s.commit()

    def _enter(self, phase: str | None, now: float) -> None:
        if phase and phase != self.phase:
            self.phase, self.phase_t0, self.phase_p0 = phase, now, self.done

    def _overall(self, event: dict[str, Any]) -> float | None:
        """The bar's position after this event, if it moves it."""
        if event.get("phase") == "eval" and "run" in event:
            return (event["run"] + 1) / event["runs"]
        if event.get("phase") == "dagger" and "round" in event:  # round 0 is the start model
            return (event["round"] + 1) / (event["rounds"] + 1)
        if "epoch" not in event:
            return None
        frac = event["epoch"] / event["epochs"]
        if event["phase"] == "autoencoder":
            self.ae_trained = True
            return _AE_SHARE * frac
        start = _AE_SHARE if self.ae_trained else 0.0
        return start + (1 - start) * frac

    def _advance(self, job: Job, overall: float, now: float) -> None:
        self.done = overall
        job.progress = round(min(overall, 0.99), 4)
        gained, spent = overall - self.phase_p0, now - self.phase_t0
        job.eta_s = round(spent / gained * (1 - overall), 1) if gained > 0 else None

    def should_stop(self) -> bool:
        """Whether the user asked the job to stop (the job row is read at most every 0.5 s)."""
        now = time.monotonic()
        if now - self.last_cancel_check > 0.5:
            self.last_cancel_check = now
            with Session(self.engine) as s:
                job = s.get(Job, self.job_id)
                self.cancel = bool(job and job.cancel_requested)
        return self.cancel


def _finish(engine: Engine, job_id: int, **fields: Any) -> None:
    """Set the job's final fields and when it finished."""
    with Session(engine) as s:
        job = s.get(Job, job_id)
        assert job is not None
        for k, v in fields.items():
            setattr(job, k, v)
        job.finished_at = datetime.now(UTC)
        s.add(job)
        s.commit()


JobOutcome = tuple[dict[str, Any], dict[str, Any]]  # the job's metrics and result


def _eval_progress(run: dict[str, Any], runs: int) -> dict[str, Any]:
    """The progress event of one finished evaluation run."""
    f = run["failures"]
    return {
        "phase": "eval",
        "run": run["run"],
        "runs": runs,
        "failures": f,
        "distance_m": run["distance_m"],
        "log": f"run {run['run'] + 1}/{runs} ({run.get('world')}, start {run['start']}): falls "
        f"{f['falling']}, lost {f['lost_trajectory']}, too near {f['too_near_wall']}, "
        f"{run['distance_m']:.0f} m",
    }


def _one_thread() -> None:
    """Torch on one thread: a job has one core, and the live simulation keeps the rest. Under
    load, two threads fighting for two busy cores trained the autoencoder 9 times slower."""
    import torch

    torch.set_num_threads(1)


def _run_eval(
    params: dict[str, Any], report: _Reporter, engine: Engine, models_dir: Path
) -> JobOutcome:
    """An evaluation job: the protocol on one world or several, reported run by run."""
    from rdlnav.evaluation import evaluate
    from rdlnav.learning import Cancelled
    from rdlnav.settings import get_settings

    _one_thread()
    names = params.get("worlds") or [params["world"]]
    worlds = params.get("world_paths") or [params.get("world_path") or params["world"]]
    starts = params.get("starts")
    runs = len(starts) if starts else int(params.get("runs", 5))
    total = runs * len(worlds)

    def on_run(run: dict[str, Any]) -> None:
        report(_eval_progress(run, total))
        if report.should_stop():
            raise Cancelled

    report({"phase": "eval", "log": f"evaluating {params['model']} on {', '.join(names)}"})
    record = evaluate(
        params["model"],
        worlds,
        models_dir=models_dir,
        worlds_dir=get_settings().worlds_dir,
        runs=runs,
        starts=starts,
        steps=int(params.get("steps", 1800)),
        seed=int(params.get("seed", 0)),
        mode=params.get("mode"),
        workers=1,  # one core for the job: the live simulation keeps the other
        group=params.get("group"),
        on_run=on_run,
    )
    metrics = {"mean": record.mean, "std": record.std}
    return metrics, {"evaluation_id": record.id, "model_id": record.model, "world": record.world}


def _run_train(
    params: dict[str, Any], report: _Reporter, engine: Engine, models_dir: Path
) -> JobOutcome:
    """A training job: one TrainCfg from the job's parameters."""
    from rdlnav.learning import TrainCfg, train

    _one_thread()
    record = train(
        TrainCfg.from_params(params),
        engine=engine,
        models_dir=models_dir,
        progress=report,
        should_stop=report.should_stop,
    )
    return record.metrics, {"model_id": record.id, "controller": record.kind, "path": record.path}


def _run_collect(
    params: dict[str, Any], report: _Reporter, engine: Engine, models_dir: Path
) -> JobOutcome:
    """A collect job: the noisy expert's demonstrations, recorded at simulation speed."""
    from rdlnav.jobs.collect import CollectCfg, run_collect

    cfg = CollectCfg.from_params(params)
    report({"phase": "collect", "log": f"collecting {cfg.frames} frames on {cfg.world}"})
    metrics, result = run_collect(
        cfg,
        engine=engine,
        world_path=params.get("world_path") or cfg.world,
        models_dir=models_dir,
        on_frames=report.frames,
        should_stop=report.should_stop,
    )
    report({"phase": "collect", "log": _collected(metrics)})
    return metrics, result


def _collected(metrics: dict[str, Any]) -> str:
    return (
        f"recorded {metrics['frames']} frames in {metrics['episodes']} episodes in "
        f"{metrics['wall_s']:.0f} s ({metrics['frames_per_s']} frames/s)"
    )


def _run_dagger(
    params: dict[str, Any], report: _Reporter, engine: Engine, models_dir: Path
) -> JobOutcome:
    """A DAgger job: rounds of driving watched by the expert, retraining and validation."""
    from rdlnav.jobs.dagger import run_dagger_job
    from rdlnav.settings import get_settings

    _one_thread()
    return run_dagger_job(
        params | {"run": params.get("run") or f"job-{report.job_id}"},
        db_url=str(engine.url.render_as_string(hide_password=False)),
        models_dir=models_dir,
        worlds_dir=get_settings().worlds_dir,
        report=report,
        should_stop=report.should_stop,
    )


Run = Callable[[dict[str, Any], _Reporter, Engine, Path], JobOutcome]
_RUNS: dict[str, Run] = {  # any other kind: training
    "eval": _run_eval,
    "collect": _run_collect,
    "dagger": _run_dagger,
}


def _start(engine: Engine, job_id: int) -> tuple[str, dict[str, Any]]:
    """Mark the job running in this process; its kind and parameters."""
    with Session(engine) as s:
        job = s.get(Job, job_id)
        assert job is not None
        job.status, job.pid, job.started_at = "running", os.getpid(), datetime.now(UTC)
        kind, params = job.kind, dict(job.params)
        s.add(job)
        s.commit()
    return kind, params


def _refusals() -> tuple[type[Exception], ...]:
    """The errors whose message says all: a model, data set, world, evaluation or recording
    that cannot be used. Any other exception is a bug, and its traceback goes to the job's log."""
    from rdlnav.data import RecorderError, StorageError
    from rdlnav.evaluation import EvalError
    from rdlnav.learning import DatasetError, DriverError, ModelError
    from rdlnav.world import WorldFileError

    return (
        ModelError,
        DatasetError,
        DriverError,
        EvalError,
        WorldFileError,
        RecorderError,
        StorageError,
    )


def _page_words(e: Exception) -> str:
    """A refusal in the words of the web pages, which run the jobs (not the CLI's)."""
    from rdlnav.learning.guardrails import NoEpisodes

    return e.page_text() if isinstance(e, NoEpisodes) else str(e)


def _ended(
    run: Run, params: dict[str, Any], report: _Reporter, engine: Engine, models_dir: Path
) -> dict[str, Any]:
    """Run the job; the fields of its row once it has ended: how, and why."""
    from rdlnav.jobs.collect import CollectStopped
    from rdlnav.learning import Cancelled

    cancelled = {"status": "cancelled", "error": "cancelled by the user"}
    try:
        metrics, result = run(params, report, engine, models_dir)
    except CollectStopped as stop:  # what was recorded stays, and the job lists it
        metrics, result = stop.outcome
        report({"phase": "collect", "log": "cancelled: " + _collected(metrics)})
        return cancelled | {"metrics": metrics, "result": result}
    except Cancelled:
        return cancelled
    except _refusals() as e:
        reason = _page_words(e)
        report({"phase": "error", "log": reason})
        return {"status": "failed", "error": reason}
    except Exception as e:  # noqa: BLE001 (every failure becomes the job's stated reason)
        report({"phase": "error", "log": traceback.format_exc(limit=5)})
        return {"status": "failed", "error": f"{type(e).__name__}: {e}"}
    if "warnings" in metrics:
        result = result | {"warnings": metrics["warnings"]}
    done = {"status": "succeeded", "progress": 1.0, "eta_s": 0.0}
    return done | {"metrics": metrics, "result": result}


def worker_main(job_id: int, db_url: str, models_dir: str) -> None:
    """Entry point of a worker process: run job `job_id` (training, evaluation or collection)
    to its end."""
    engine = make_engine(db_url)
    kind, params = _start(engine, job_id)
    report = _Reporter(engine, job_id)
    run = _RUNS.get(kind, _run_train)
    _finish(engine, job_id, **_ended(run, params, report, engine, Path(models_dir)))
    engine.dispose()
