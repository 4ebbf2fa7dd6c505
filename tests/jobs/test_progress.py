"""A job's time left comes from the rate of its current phase, not of the whole job."""

from __future__ import annotations

import pytest
from sqlmodel import Session

from rdlnav.data import Job, make_engine
from rdlnav.jobs import worker


class _Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> _Clock:
    c = _Clock()
    monkeypatch.setattr(worker.time, "monotonic", c)
    return c


def _reporter(db_url: str) -> tuple[worker._Reporter, int]:
    engine = make_engine(db_url)
    with Session(engine) as s:
        job = Job(kind="train", status="running")
        s.add(job)
        s.commit()
        return worker._Reporter(engine, job.id), job.id


def _job(rep: worker._Reporter, job_id: int) -> Job:
    with Session(rep.engine) as s:
        return s.get(Job, job_id)


def test_slow_loading_does_not_inflate_the_time_left(db_url: str, clock: _Clock) -> None:
    rep, job_id = _reporter(db_url)
    rep({"phase": "data", "log": "loading"})
    clock.t += 100  # the data took 100 s to load
    rep({"phase": "autoencoder", "log": "training the autoencoder"})
    clock.t += 10
    rep({"phase": "autoencoder", "epoch": 75, "epochs": 150, "loss": 0.5})
    job = _job(rep, job_id)
    # Half the autoencoder (a quarter of the bar) in 10 s: 0.875 of the bar left at 1/80 a s.
    assert job.progress == pytest.approx(0.125) and job.eta_s == pytest.approx(70.0)
    assert job.phase == "autoencoder"


def test_a_faster_phase_sets_its_own_rate(db_url: str, clock: _Clock) -> None:
    rep, job_id = _reporter(db_url)
    rep({"phase": "autoencoder", "log": "training the autoencoder"})
    clock.t += 100
    rep({"phase": "autoencoder", "epoch": 150, "epochs": 150, "loss": 0.5})
    rep({"phase": "controller", "log": "fitting"})
    clock.t += 3
    rep({"phase": "controller", "epoch": 300, "epochs": 600, "loss": 10.0})
    job = _job(rep, job_id)
    # 0.375 of the bar in 3 s: the last 0.375 takes 3 s, whatever the autoencoder took.
    assert job.progress == pytest.approx(0.625) and job.eta_s == pytest.approx(3.0)


def test_a_collect_job_counts_frames(db_url: str, clock: _Clock) -> None:
    rep, job_id = _reporter(db_url)
    rep({"phase": "collect", "log": "collecting"})
    clock.t += 20  # the world loads
    rep.frames(0, 5640)
    clock.t += 15
    rep.frames(846, 5640)
    job = _job(rep, job_id)
    assert job.progress == pytest.approx(0.15) and job.eta_s == pytest.approx(85.0)
