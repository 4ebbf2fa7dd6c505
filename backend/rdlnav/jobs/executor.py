"""The job executor: one worker process per job (or one Ray task), watched from the server.

With RDLNAV_RAY_ADDRESS set, a job is a Ray task running the same worker entry point on the
cluster; it reports through the job's rows, so the database must be one the nodes reach
(PostgreSQL, or a SQLite file on a local head) and models/ a folder they share.

The server process never trains: it spawns a worker (multiprocessing, spawn) and a monitor
thread watches it. A worker that dies without finishing its job (a crash, an out-of-memory
kill) has its job marked failed with the exit code; a cancel is asked through the job row and
enforced by terminating the worker if it does not stop by itself. Each change of a job's state
(queued, running, and how it ended) is one line of the server's log.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import threading
import time
from collections import deque
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import Engine
from sqlmodel import Session, select

from rdlnav.data import JOB_ACTIVE, Job
from rdlnav.jobs.worker import worker_main
from rdlnav.settings import get_settings

__all__ = ["LocalExecutor", "mark_interrupted_jobs"]

log = logging.getLogger(__name__)
_CANCEL_GRACE_S = 5.0


def mark_interrupted_jobs(engine: Engine) -> list[int]:
    """Jobs left queued or running by a server that is gone become interrupted."""
    ids = []
    with Session(engine) as s:
        for job in s.exec(select(Job).where(Job.status.in_(JOB_ACTIVE))).all():  # type: ignore[attr-defined]
            job.status, job.error = "interrupted", "the server stopped while the job was active"
            job.finished_at = datetime.now(UTC)
            s.add(job)
            ids.append(job.id)
        s.commit()
    return ids


def _ray_job(job_id: int, db_url: str, models_dir: str) -> None:
    """A job as a Ray task: the same worker entry point, on a cluster node."""
    worker_main(job_id, db_url, models_dir)


class _RayJob:
    """A Ray task behind the interface the watcher uses for a worker process."""

    def __init__(self, ref: Any) -> None:
        self.ref, self.exitcode, self.error = ref, None, None

    def is_alive(self) -> bool:
        import ray

        done, _ = ray.wait([self.ref], timeout=0)
        if not done:
            return True
        try:
            ray.get(self.ref)
            self.exitcode = 0
        except Exception as e:  # noqa: BLE001 (a crashed or cancelled task: the job's reason)
            self.exitcode, self.error = 1, f"the Ray task ended: {type(e).__name__}: {e}"[:500]
        return False

    def terminate(self) -> None:
        import ray

        ray.cancel(self.ref, force=True)

    def join(self, timeout: float | None = None) -> None:
        import ray

        ray.wait([self.ref], timeout=timeout)


def _exit_reason(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"the worker process was killed ({name})"
    return f"the worker process exited with code {code} before finishing"


def _describe(job: Job) -> str:
    """A job's kind, and for training the controller."""
    controller = (job.params or {}).get("controller") if job.kind == "train" else None
    return f"{job.kind} {controller}" if controller else job.kind


def _took(job: Job) -> str:
    if job.started_at is None or job.finished_at is None:
        return ""
    start, end = job.started_at, job.finished_at
    if (start.tzinfo is None) != (end.tzinfo is None):  # SQLite returns them without a zone
        start, end = start.replace(tzinfo=None), end.replace(tzinfo=None)
    return f" after {(end - start).total_seconds():.1f} s"


def _default_max_running() -> int:
    """Local workers at once: half the cores (the live simulation and the server keep the
    rest), at least two."""
    return max(2, (os.cpu_count() or 2) // 2)


class LocalExecutor:
    """Runs jobs in local worker processes, at most `max_running` at once (the others wait,
    queued, in the order they came); on a Ray cluster, Ray schedules them."""

    def __init__(
        self, engine: Engine, *, db_url: str, models_dir: Path, max_running: int | None = None
    ) -> None:
        self.engine, self.db_url, self.models_dir = engine, db_url, models_dir
        self.max_running = max_running or _default_max_running()
        self._ctx = mp.get_context("spawn")
        self._procs: dict[int, Any] = {}
        self._queued: deque[int] = deque()
        self._cancel_at: dict[int, float] = {}
        self._seen: dict[int, str] = {}  # the state of each watched job last logged
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="rdlnav-jobs", daemon=True)

    def start(self) -> None:
        """Start watching the workers."""
        self._thread.start()

    def stop(self) -> None:
        """Stop watching; running workers are terminated and their jobs interrupted."""
        self._stop.set()
        self._thread.join(timeout=5)
        with self._lock:
            for proc in self._procs.values():
                proc.terminate()
            for proc in self._procs.values():
                proc.join(timeout=5)
            self._procs.clear()
        for job_id in mark_interrupted_jobs(self.engine):
            log.info("job %s interrupted: the server stopped", job_id)

    def submit(self, *, kind: str, params: dict[str, Any]) -> Job:
        """Create a job row and start its worker, or queue it while `max_running` run."""
        with Session(self.engine) as s:
            job = Job(kind=kind, params=params)
            s.add(job)
            s.commit()
            s.refresh(job)
        self._log_state(job)
        with self._lock:
            self._queued.append(job.id)
        self._start_queued()
        return job

    def _start_queued(self) -> None:
        """Start the oldest queued jobs while fewer than `max_running` workers run."""
        ray = bool(get_settings().ray_address)
        with self._lock:
            while self._queued and (ray or len(self._procs) < self.max_running):
                job_id = self._queued.popleft()
                try:
                    self._procs[job_id] = self._launch(job_id)
                except Exception as e:  # noqa: BLE001 (the job says why it never ran)
                    log.exception("job %s could not start", job_id)
                    self._fail(job_id, f"the worker could not start: {type(e).__name__}: {e}")

    def _fail(self, job_id: int, reason: str) -> None:
        with Session(self.engine) as s:
            job = s.get(Job, job_id)
            if job is None:
                return
            job.status, job.error, job.finished_at = "failed", reason[:500], datetime.now(UTC)
            s.add(job)
            s.commit()
            s.refresh(job)
            self._log_state(job)

    def _launch(self, job_id: int) -> Any:
        address = get_settings().ray_address
        if address:  # the job is a task on the Ray cluster; it reports through the job row
            import ray

            from rdlnav._ray import ensure_ray

            ensure_ray(address)
            task = ray.remote(num_cpus=1, max_retries=0)(_ray_job)
            return _RayJob(task.remote(job_id, self.db_url, str(self.models_dir)))
        proc = self._ctx.Process(
            target=worker_main,
            args=(job_id, self.db_url, str(self.models_dir)),
            name=f"rdlnav-job-{job_id}",
            daemon=True,
        )
        proc.start()
        return proc

    def cancel(self, job_id: int) -> None:
        """Ask a job to stop: a queued one never starts; a running worker is terminated if it
        has not stopped within 5 s."""
        with self._lock:
            waiting = job_id in self._queued
            if waiting:
                self._queued.remove(job_id)
        with Session(self.engine) as s:
            job = s.get(Job, job_id)
            if job is None or job.status not in JOB_ACTIVE:
                return
            job.cancel_requested = True
            if waiting:
                job.status, job.error = "cancelled", "cancelled by the user"
                job.finished_at = datetime.now(UTC)
            s.add(job)
            s.commit()
            s.refresh(job)
            if waiting:
                self._log_state(job)
                self._seen.pop(job_id, None)
        if not waiting:
            self._cancel_at[job_id] = time.monotonic()

    def _watch(self) -> None:
        while not self._stop.wait(0.3):
            with self._lock:
                items = list(self._procs.items())
            for job_id, proc in items:
                try:
                    self._check(job_id, proc)
                except Exception:  # the watch outlives any one bad check
                    log.exception("job %s check failed", job_id)
            try:
                self._start_queued()
            except Exception:  # a worker that cannot start leaves the others watched
                log.exception("a queued job could not start")

    def _log_state(self, job: Job) -> None:
        """One log line when a job's state differs from the one last logged."""
        if job.id is None or self._seen.get(job.id) == job.status:
            return
        self._seen[job.id] = job.status
        what = f"job {job.id} ({_describe(job)}) {job.status}"
        if job.status == "failed":
            log.warning("%s: %s", what, job.error)
        elif job.status in JOB_ACTIVE:
            log.info("%s", what)
        else:
            log.info("%s%s", what, _took(job))

    def _check(self, job_id: int, proc: Any) -> None:
        with Session(self.engine) as s:
            job = s.get(Job, job_id)
            if job is not None:
                self._log_state(job)
        asked = self._cancel_at.get(job_id)
        if proc.is_alive():
            if asked is not None and time.monotonic() - asked > _CANCEL_GRACE_S:
                proc.terminate()
            return
        proc.join()
        with self._lock:
            self._procs.pop(job_id, None)
        self._cancel_at.pop(job_id, None)
        with Session(self.engine) as s:
            job = s.get(Job, job_id)
            if job is None or job.status not in JOB_ACTIVE:
                if job is not None:
                    self._log_state(job)
                self._seen.pop(job_id, None)
                return
            if job.cancel_requested:
                job.status, job.error = "cancelled", "cancelled by the user"
            else:
                job.status = "failed"
                job.error = getattr(proc, "error", None) or _exit_reason(proc.exitcode)
            job.finished_at = datetime.now(UTC)
            s.add(job)
            s.commit()
            s.refresh(job)
            self._log_state(job)
        self._seen.pop(job_id, None)
