"""The worker side of a job: runs in its own process, reports through the job's rows."""

from __future__ import annotations

import time
import traceback
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlmodel import Session

from rdlnav.data import Job, JobEvent, make_engine

__all__ = ["train_cfg_from_params", "worker_main"]

_AE_SHARE = 0.4  # share of the progress bar for the autoencoder when one is trained


def train_cfg_from_params(params: dict[str, Any]):  # noqa: ANN201 (TrainCfg)
    """A TrainCfg from a job's JSON parameters (validated by the API before queueing)."""
    from rdlnav.learning import TrainCfg

    cfg = TrainCfg(
        controller=params.get("controller", "rdl"),
        episodes=params.get("episodes"),
        autoencoder_episodes=params.get("autoencoder_episodes"),
        autoencoder_id=params.get("autoencoder_id"),
        seed=int(params.get("seed", 0)),
        output_mode=params.get("output_mode", "continuous"),
    )
    if params.get("epochs"):
        n = int(params["epochs"])
        cfg = replace(cfg, rdl=replace(cfg.rdl, epochs=n), mlp_lstm=replace(cfg.mlp_lstm, epochs=n))
    if params.get("autoencoder_epochs"):
        cfg = replace(
            cfg, autoencoder=replace(cfg.autoencoder, epochs=int(params["autoencoder_epochs"]))
        )
    return cfg


class _Reporter:
    """Turns training progress into JobEvent rows, progress and time left."""

    def __init__(self, engine, job_id: int) -> None:  # noqa: ANN001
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
        now = time.monotonic()
        if now - self.last_cancel_check > 0.5:
            self.last_cancel_check = now
            with Session(self.engine) as s:
                job = s.get(Job, self.job_id)
                self.cancel = bool(job and job.cancel_requested)
        return self.cancel


def _finish(engine, job_id: int, **fields: Any) -> None:  # noqa: ANN001
    with Session(engine) as s:
        job = s.get(Job, job_id)
        assert job is not None
        for k, v in fields.items():
            setattr(job, k, v)
        job.finished_at = datetime.now(UTC)
        s.add(job)
        s.commit()


def _run_eval(params: dict[str, Any], report: _Reporter, models_dir: Path) -> dict[str, Any]:
    from rdlnav.evaluation import evaluate, public
    from rdlnav.learning import Cancelled
    from rdlnav.settings import get_settings

    runs = int(params.get("runs", 5))
    done: list[dict[str, Any]] = []

    def on_run(run: dict[str, Any]) -> None:
        done.append(run)
        f = run["failures"]
        report(
            {
                "phase": "eval",
                "run": run["run"],
                "runs": runs,
                "failures": f,
                "distance_m": run["distance_m"],
                "log": f"run {run['run'] + 1}/{runs} (start {run['start']}): falls "
                f"{f['falling']}, lost {f['lost_trajectory']}, too near {f['too_near_wall']}, "
                f"{run['distance_m']:.0f} m",
            }
        )
        if report.should_stop():
            raise Cancelled

    report({"phase": "eval", "log": f"evaluating {params['model']} on {params['world']}"})
    doc = evaluate(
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
    return public(doc)


def worker_main(job_id: int, db_url: str, models_dir: str) -> None:
    """Entry point of a worker process: run job `job_id` (training or evaluation) to its end."""
    import os

    from rdlnav.learning import Cancelled, train

    engine = make_engine(db_url)
    with Session(engine) as s:
        job = s.get(Job, job_id)
        assert job is not None
        job.status, job.pid, job.started_at = "running", os.getpid(), datetime.now(UTC)
        params, kind = dict(job.params), job.kind
        s.add(job)
        s.commit()
    report = _Reporter(engine, job_id)
    try:
        if kind == "eval":
            doc = _run_eval(params, report, Path(models_dir))
            metrics = {"mean": doc["mean"], "std": doc["std"]}
            result = {"evaluation_id": doc["id"], "model_id": doc["model"], "world": doc["world"]}
        else:
            record = train(
                train_cfg_from_params(params),
                engine=engine,
                models_dir=Path(models_dir),
                progress=report,
                should_stop=report.should_stop,
            )
            metrics = record.metrics
            result = {"model_id": record.id, "controller": record.kind, "path": record.path}
    except Cancelled:
        _finish(engine, job_id, status="cancelled", error="cancelled by the user")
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
