"""The worker side of a job: runs in its own process, reports through the job's rows."""

from __future__ import annotations

import os
import time
import traceback
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import Engine
from sqlmodel import Session

from rdlnav.data import Job, JobEvent, make_engine

__all__ = ["worker_main"]

_AE_SHARE = 0.4  # share of the progress bar for the autoencoder when one is trained


class _Reporter:
    """Turns training progress into JobEvent rows, progress and time left."""

    def __init__(self, engine: Engine, job_id: int) -> None:
        self.engine, self.job_id = engine, job_id
        self.t0 = time.monotonic()
        self.ae_trained = False
        self.last_cancel_check = 0.0
        self.cancel = False

    def __call__(self, event: dict[str, Any]) -> None:
        now = time.monotonic() - self.t0
        with Session(self.engine) as s:
            s.add(JobEvent(job_id=self.job_id, t=round(now, 3), data=event))
            job = s.get(Job, self.job_id)
            assert job is not None
            if event.get("phase") == "autoencoder" and "epoch" in event:
                self.ae_trained = True
            if event.get("phase") == "eval" and "run" in event:
                overall = (event["run"] + 1) / event["runs"]
                job.progress = round(min(overall, 0.99), 4)
                job.eta_s = round(now / overall * (1 - overall), 1)
            elif "epoch" in event:
                frac = event["epoch"] / event["epochs"]
                if event["phase"] == "autoencoder":
                    overall = _AE_SHARE * frac
                else:
                    start = _AE_SHARE if self.ae_trained else 0.0
                    overall = start + (1 - start) * frac
                job.progress = round(min(overall, 0.99), 4)
                job.eta_s = round(now / overall * (1 - overall), 1) if overall > 0 else None
            job.phase = event.get("phase", job.phase)
            s.add(job)
            s.commit()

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
        "log": f"run {run['run'] + 1}/{runs} (start {run['start']}): falls "
        f"{f['falling']}, lost {f['lost_trajectory']}, too near {f['too_near_wall']}, "
        f"{run['distance_m']:.0f} m",
    }


def _run_eval(params: dict[str, Any], report: _Reporter, models_dir: Path) -> JobOutcome:
    """An evaluation job: the protocol on one world, reported run by run."""
    from rdlnav.evaluation import evaluate
    from rdlnav.learning import Cancelled
    from rdlnav.settings import get_settings

    runs = int(params.get("runs", 5))

    def on_run(run: dict[str, Any]) -> None:
        report(_eval_progress(run, runs))
        if report.should_stop():
            raise Cancelled

    report({"phase": "eval", "log": f"evaluating {params['model']} on {params['world']}"})
    record = evaluate(
        params["model"],
        params.get("world_path") or params["world"],
        models_dir=models_dir,
        worlds_dir=get_settings().worlds_dir,
        runs=runs,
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

    record = train(
        TrainCfg.from_params(params),
        engine=engine,
        models_dir=models_dir,
        progress=report,
        should_stop=report.should_stop,
    )
    return record.metrics, {"model_id": record.id, "controller": record.kind, "path": record.path}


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
    """The errors whose message says all: a model, data set, world or evaluation that cannot
    be used. Any other exception is a bug, and its traceback goes to the job's log."""
    from rdlnav.evaluation import EvalError
    from rdlnav.learning import DatasetError, DriverError, ModelError
    from rdlnav.world import WorldFileError

    return (ModelError, DatasetError, DriverError, EvalError, WorldFileError)


def worker_main(job_id: int, db_url: str, models_dir: str) -> None:
    """Entry point of a worker process: run job `job_id` (training or evaluation) to its end."""
    from rdlnav.learning import Cancelled

    engine = make_engine(db_url)
    kind, params = _start(engine, job_id)
    report = _Reporter(engine, job_id)
    try:
        if kind == "eval":
            metrics, result = _run_eval(params, report, Path(models_dir))
        else:
            metrics, result = _run_train(params, report, engine, Path(models_dir))
    except Cancelled:
        _finish(engine, job_id, status="cancelled", error="cancelled by the user")
    except _refusals() as e:
        report({"phase": "error", "log": str(e)})
        _finish(engine, job_id, status="failed", error=str(e))
    except Exception as e:  # noqa: BLE001 (every failure becomes the job's stated reason)
        report({"phase": "error", "log": traceback.format_exc(limit=5)})
        _finish(engine, job_id, status="failed", error=f"{type(e).__name__}: {e}")
    else:
        _finish(
            engine,
            job_id,
            status="succeeded",
            progress=1.0,
            eta_s=0.0,
            metrics=metrics,
            result=result,
        )
    engine.dispose()
