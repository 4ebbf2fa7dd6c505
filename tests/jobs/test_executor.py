"""Jobs left active by a stopped server become interrupted at the next start."""

from __future__ import annotations

from sqlmodel import Session

from rdlnav.data import Job, make_engine
from rdlnav.jobs import mark_interrupted_jobs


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
