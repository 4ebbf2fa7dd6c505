"""The executor: jobs queue beyond its limit and start in order, each change of state is one
log line, and jobs left active by a stopped server become interrupted at the next start."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
from sqlmodel import Session

from rdlnav.data import Job, make_engine
from rdlnav.jobs import LocalExecutor, mark_interrupted_jobs


def test_running_jobs_are_marked_interrupted_after_a_restart(db_url: str) -> None:
    engine = make_engine(db_url)
    with Session(engine) as s:
        s.add_all(
            [
                Job(kind="train", status="running"),
                Job(kind="train", status="queued"),
                Job(kind="train", status="succeeded"),
            ]
        )
        s.commit()
    assert sorted(mark_interrupted_jobs(engine)) == [1, 2]
    with Session(engine) as s:
        assert [s.get(Job, i).status for i in (1, 2, 3)] == [
            "interrupted",
            "interrupted",
            "succeeded",
        ]
        assert "server stopped" in s.get(Job, 1).error


class _FakeWorker:
    """A worker process that is alive until the test ends it."""

    def __init__(self) -> None:
        self.alive, self.exitcode = True, None

    def is_alive(self) -> bool:
        return self.alive

    def join(self, timeout: float | None = None) -> None:
        pass

    def terminate(self) -> None:
        self.alive = False


def test_jobs_wait_queued_beyond_the_limit_and_start_in_order(
    db_url: str, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    engine = make_engine(db_url)
    ex = LocalExecutor(engine, db_url=db_url, models_dir=tmp_path, max_running=1)
    launched: dict[int, _FakeWorker] = {}

    def launch(job_id: int) -> _FakeWorker:
        launched[job_id] = _FakeWorker()
        return launched[job_id]

    ex._launch = launch  # type: ignore[method-assign]
    caplog.set_level(logging.INFO, logger="rdlnav.jobs.executor")
    a, b, c = (ex.submit(kind="train", params={"controller": "sdl"}) for _ in range(3))
    assert list(launched) == [a.id]
    ex.cancel(c.id)  # a queued job that is cancelled never starts
    with Session(engine) as s:
        assert [s.get(Job, j.id).status for j in (a, b, c)] == ["queued", "queued", "cancelled"]
        job = s.get(Job, a.id)  # the worker finishes its job and exits
        job.status = "succeeded"
        s.add(job)
        s.commit()
    launched[a.id].alive = False
    ex._check(a.id, launched[a.id])
    ex._start_queued()
    assert list(launched) == [a.id, b.id]
    lines = [r.getMessage() for r in caplog.records]
    assert f"job {a.id} (train sdl) queued" in lines
    assert f"job {c.id} (train sdl) cancelled" in lines[3]
    assert any(line.startswith(f"job {a.id} (train sdl) succeeded") for line in lines), lines
