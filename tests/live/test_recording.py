"""Recordings: a discarded episode is gone, and each takeover is an episode of its own."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator

import pytest
from sqlmodel import Session, select

from rdlnav.data import Episode, Frame, make_engine
from rdlnav.live.commands import StartRecording
from rdlnav.live.errors import SessionError
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.recording import Recordings
from rdlnav.live.world_state import Run, WorldState
from rdlnav.sim import Simulation


@pytest.fixture
def world_state(tiny_world) -> Iterator[WorldState]:  # noqa: ANN001
    sim = Simulation(tiny_world)
    run = Run(start_index=0, obs=sim.reset(0), trail=deque())
    yield WorldState(world=tiny_world, sim=sim, controller=KeyboardController(), run=run)
    sim.close()


def test_a_discarded_episode_and_its_frames_are_deleted(
    world_state: WorldState, db_url: str
) -> None:
    engine = make_engine(db_url)
    rec = Recordings(engine)
    ep_id = rec.start(world_state, StartRecording(notes="to be thrown away"))
    for _ in range(3):
        assert rec.add(world_state, world_state.run.obs, 0.0, human=False) is None
    assert rec.discard() == ep_id
    with Session(engine) as s:
        assert s.get(Episode, ep_id) is None
        assert s.exec(select(Frame).where(Frame.episode_id == ep_id)).all() == []
    with pytest.raises(SessionError, match="not recording: there is no current episode"):
        rec.discard()


def test_a_takeover_is_recorded_until_the_model_drives_again(
    world_state: WorldState, db_url: str
) -> None:
    engine = make_engine(db_url)
    rec = Recordings(engine)
    world_state.driver_name = "model:sdl-1"
    for _ in range(2):
        rec.add(world_state, world_state.run.obs, 30.0, human=True)
    takeover = rec.takeover.episode_id
    assert takeover is not None and not rec.episode.recording
    rec.add(world_state, world_state.run.obs, 0.0, human=False)
    assert not rec.takeover.recording, "a step the model drove closes the takeover episode"
    with Session(engine) as s:
        ep = s.get(Episode, takeover)
        commands = s.exec(select(Frame.command).where(Frame.episode_id == takeover)).all()
    assert ep.status == "complete" and ep.driver == "keyboard" and ep.world == "tiny"
    assert ep.tags == ["intervention", "model:sdl-1"]
    assert ep.notes == "takeover while model:sdl-1 drove"
    assert commands == [30.0, 30.0]


def test_closing_marks_what_still_records_interrupted(
    world_state: WorldState, db_url: str
) -> None:
    engine = make_engine(db_url)
    rec = Recordings(engine)
    ep_id = rec.start(world_state, StartRecording())
    with pytest.raises(SessionError, match=f"already recording episode {ep_id}"):
        rec.start(world_state, StartRecording())
    rec.close("interrupted")
    with Session(engine) as s:
        assert s.get(Episode, ep_id).status == "interrupted"
    with pytest.raises(SessionError, match="^not recording$"):
        rec.stop()


def test_each_recording_start_and_stop_is_one_log_line(
    world_state: WorldState, db_url: str, caplog: pytest.LogCaptureFixture
) -> None:
    rec = Recordings(make_engine(db_url))
    world_state.driver_name = "expert"
    with caplog.at_level("INFO", logger="rdlnav.live.recording"):
        ep_id = rec.start(world_state, StartRecording())
        for _ in range(2):
            rec.add(world_state, world_state.run.obs, 0.0, human=False)
        assert rec.stop() == {"episode_id": ep_id, "frames": 2}
        world_state.driver_name = "model:rdl-1"
        rec.add(world_state, world_state.run.obs, 30.0, human=True)
        takeover = rec.takeover.episode_id
        rec.end_takeover()
    lines = [r.getMessage() for r in caplog.records if r.name == "rdlnav.live.recording"]
    assert lines == [
        f"recording episode {ep_id} started: driver expert, world tiny",
        f"recording episode {ep_id} stopped (complete): 2 frames, driver expert",
        f"recording episode {takeover} started: driver keyboard (taking over from model:rdl-1),"
        " world tiny",
        f"recording episode {takeover} stopped (complete): 1 frame, driver keyboard (taking"
        " over from model:rdl-1)",
    ]
