"""The episode pages' queries: the table's counts agree with the frames, filters, bulk edits."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
from sqlmodel import Session, select

from rdlnav.control import COMMANDS
from rdlnav.data import Episode, Frame, make_engine
from rdlnav.data.queries import (
    BulkError,
    EpisodeNotFound,
    bulk_update,
    episode_poses,
    episode_table,
    episode_tracks,
)
from rdlnav.sim import FAILURE_KEYS
from tests.conftest import record_demos, write_world


@pytest.fixture
def db(tmp_path: Path, db_url: str) -> Session:
    record_demos(db_url, write_world(tmp_path))
    with Session(make_engine(db_url)) as session:
        session.add(Episode(world="other", driver="expert", control_period_s=0.4))  # no frames
        session.commit()
        yield session


def test_the_table_counts_what_the_frames_hold(db: Session) -> None:
    rows = episode_table(session=db, commands=COMMANDS.values)
    assert [r.id for r in rows] == [4, 3, 2, 1]
    for row in rows:
        frames = db.exec(select(Frame).where(Frame.episode_id == row.id)).all()
        assert row.failures == {k: sum(bool(getattr(f, k)) for f in frames) for k in FAILURE_KEYS}
        hist = Counter(f.command for f in frames)
        assert row.commands == {str(int(c)): hist.get(c, 0) for c in COMMANDS.values}
        assert row.duration_s == pytest.approx(row.frames * 0.4)
    assert sum(rows[1].commands.values()) == 40 and sum(rows[0].commands.values()) == 0


def test_filters_and_sorting(db: Session) -> None:
    def ids(**kw: object) -> list[int]:
        return [r.id for r in episode_table(session=db, commands=COMMANDS.values, **kw)]

    assert ids(world="other") == [4]
    assert ids(tag="demo", sort="id") == [1, 2]
    assert ids(sort="frames")[0] == 4 and ids(sort="-frames")[-1] == 4
    bulk_update(session=db, ids=[1, 3], action="split", value="val")
    bulk_update(session=db, ids=[3], action="delete")
    assert ids(split="val") == [1]
    assert ids(deleted=True) == [3]


def test_a_bulk_edit_with_a_missing_episode_changes_nothing(db: Session) -> None:
    with pytest.raises(EpisodeNotFound, match="no episode 99"):
        bulk_update(session=db, ids=[1, 99], action="tag", value="x")
    assert "x" not in db.get(Episode, 1).tags
    with pytest.raises(BulkError, match="split must be"):
        bulk_update(session=db, ids=[1], action="split", value="holdout")
    with pytest.raises(BulkError, match="tag needs a value"):
        bulk_update(session=db, ids=[1], action="tag")


def test_tracks_and_poses_follow_the_frame_order(db: Session) -> None:
    tracks = episode_tracks(session=db, episode_id=1)
    assert tracks["index"] == list(range(40)) and tracks["command"] == tracks["recorded"]
    poses = episode_poses(session=db, episode_id=1)
    assert [p["x"] for p in poses] == tracks["x"] and set(poses[0]) == {
        "x",
        "y",
        "yaw_deg",
        "route_s",
        "wall_distance_m",
    }
