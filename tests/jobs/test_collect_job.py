"""A collect job in its worker: the expert's frames recorded in episodes, progress to the end,
and a cancel that keeps what was recorded with every episode closed."""

from __future__ import annotations

from pathlib import Path

from sqlmodel import Session, select

from rdlnav.data import Episode, Job, JobEvent, make_engine
from rdlnav.jobs import CollectCfg
from rdlnav.jobs.worker import worker_main
from tests.conftest import db_rows, write_world


def _job(db_url: str, params: dict, *, cancel: bool = False) -> int:
    with Session(make_engine(db_url)) as s:
        job = Job(kind="collect", params=params, cancel_requested=cancel)
        s.add(job)
        s.commit()
        return job.id


def test_a_collect_job_records_the_experts_episodes(tmp_path: Path, db_url: str) -> None:
    world = write_world(tmp_path)
    params = {"frames": 30, "episode_frames": 12, "world": "tiny", "world_path": str(world)}
    job_id = _job(db_url, params | {"tag": "demo", "label": "clean", "noise": 1.0})
    worker_main(job_id, db_url, str(tmp_path / "m"))
    engine = make_engine(db_url)
    with Session(engine) as s:
        job = s.get(Job, job_id)
        episodes = s.exec(select(Episode).order_by(Episode.id)).all()
        logs = [e.data.get("log", "") for e in s.exec(select(JobEvent)).all()]
    assert job.status == "succeeded", job.error
    assert (job.progress, job.eta_s, job.phase) == (1.0, 0.0, "collect")
    assert [(e.frames, e.status, e.tags, e.driver) for e in episodes] == [
        (12, "complete", ["demo"], "expert"),
        (12, "complete", ["demo"], "expert"),
        (6, "complete", ["demo"], "expert"),
    ]
    assert job.result["episodes"] == [
        {"id": e.id, "frames": e.frames, "status": "complete"} for e in episodes
    ]
    assert job.result["selector"] == "world=tiny,tag=demo"
    assert job.metrics["frames"] == 30 and job.metrics["frames_per_s"] > 0
    assert any(line.startswith("recorded 30 frames in 3 episodes") for line in logs), logs
    # Clean labels: where the noise steered otherwise, the applied command is kept beside.
    [(differ,)] = db_rows(db_url, "select count(*) from frame where applied is not null")
    assert 0 < differ < 30


def test_a_cancelled_collect_keeps_its_frames_and_closes_the_episode(
    tmp_path: Path, db_url: str
) -> None:
    world = write_world(tmp_path)
    params = {"frames": 500, "world": "tiny", "world_path": str(world), "tag": "demo"}
    job_id = _job(db_url, params, cancel=True)  # the first progress report sees the cancel
    worker_main(job_id, db_url, str(tmp_path / "m"))
    with Session(make_engine(db_url)) as s:
        job = s.get(Job, job_id)
        [episode] = s.exec(select(Episode)).all()
    assert job.status == "cancelled" and job.error == "cancelled by the user"
    assert episode.status == "interrupted" and episode.ended_at is not None
    assert episode.frames >= 1
    assert job.result["episodes"] == [
        {"id": episode.id, "frames": episode.frames, "status": "interrupted"}
    ]
    assert job.metrics["frames"] == episode.frames


def test_the_default_recipe_is_the_papers_data_set_with_recoveries() -> None:
    cfg = CollectCfg()
    assert (cfg.frames, cfg.noise, cfg.label, cfg.world, cfg.tag) == (
        5640,
        0.5,
        "clean",
        "train",
        "demo",
    )
    assert cfg.frames % cfg.episode_frames == 0
    assert CollectCfg.from_params({"frames": 10, "noise": None, "other": 1}).frames == 10
