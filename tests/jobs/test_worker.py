"""A job's worker: a model it cannot use fails the job with the model's words, no traceback."""

from __future__ import annotations

from pathlib import Path

from sqlmodel import Session, select

from rdlnav.data import Job, JobEvent, make_engine
from rdlnav.jobs.worker import worker_main
from tests.conftest import record_demos, write_world


def test_an_evaluation_of_damaged_weights_fails_naming_the_file(
    tmp_path: Path, db_url: str
) -> None:
    from rdlnav.learning import TrainCfg, train

    world, models = write_world(tmp_path), tmp_path / "m"
    record_demos(db_url, world)
    engine = make_engine(db_url)
    cfg = TrainCfg.from_params({"controller": "mlp", "epochs": 1})
    model = train(cfg, engine=engine, models_dir=models)
    weights = Path(model.path) / "model.safetensors"
    weights.write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{bad")  # damaged after the job queued
    with Session(engine) as s:
        params = {"model": model.id, "world": "tiny", "world_path": str(world), "runs": 1}
        job = Job(kind="eval", params=params)
        s.add(job)
        s.commit()
        job_id = job.id
    worker_main(job_id, db_url, str(models))
    with Session(engine) as s:
        job = s.get(Job, job_id)
        logs = [e.data.get("log", "") for e in s.exec(select(JobEvent)).all()]
    assert job.status == "failed"
    assert str(weights) in job.error and "safetensors" in job.error, job.error
    assert not any("Traceback" in line for line in [job.error, *logs]), logs
