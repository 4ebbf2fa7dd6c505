"""Recordings: a discarded episode is gone, each takeover is an episode of its own, and a
failure during a recording is recorded with the supervisor's reset."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from itertools import pairwise
from pathlib import Path

import pytest
from sqlmodel import Session, select

from rdlnav.data import Episode, Frame, make_engine
from rdlnav.live.commands import StartRecording
from rdlnav.live.errors import SessionError
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.recording import Recordings
from rdlnav.live.stepping import tick
from rdlnav.live.world_state import Run, WorldState
from rdlnav.sim import Observation, SimCfg, Simulation
from rdlnav.world import BuiltWorld, load_world
from tests.conftest import write_world


@pytest.fixture
def world_state(tiny_world: BuiltWorld) -> Iterator[WorldState]:
    yield from _world_state(tiny_world)


@pytest.fixture
def pit_ahead(tmp_path: Path) -> Iterator[WorldState]:
    """The tiny world with a pit on the route ahead of its first start pose."""
    pit = "pits = [{x = 0.2, y = 4.95, radius = 0.8, depth = 0.7}]"
    yield from _world_state(load_world(write_world(tmp_path, extra_terrain=pit)))


def _world_state(world: BuiltWorld) -> Iterator[WorldState]:
    sim = Simulation(world)
    run = Run(start_index=0, obs=sim.reset(0), trail=deque())
    yield WorldState(world=world, sim=sim, controller=KeyboardController(), run=run)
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


def test_closing_marks_what_still_records_interrupted(world_state: WorldState, db_url: str) -> None:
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


def test_a_step_that_ends_in_a_fall_is_recorded_then_the_reset(
    pit_ahead: WorldState, db_url: str
) -> None:
    """Driven straight into a pit through the live session's own stepping, the recording holds
    the step that fell and then the supervisor's reset, the settle time apart."""
    w, engine = pit_ahead, make_engine(db_url)
    rec, keyboard = Recordings(engine), w.controller
    assert isinstance(keyboard, KeyboardController)  # no key held: straight ahead
    ep_id = rec.start(w, StartRecording())
    handed_on: list[Observation] = []

    def finish(obs: Observation, command: float, human: bool) -> None:
        handed_on.append(obs)
        assert rec.add(w, obs, command, human=human) is None

    for _ in range(int(30 / 0.05)):  # 30 simulated seconds at most, in the server's ticks
        tick(w, 0.05, keyboard, finish=finish, show=lambda *_: None)
        if len(handed_on) > 1 and handed_on[-1].reset:  # the run's first step is a reset too
            break
    rec.stop()
    with Session(engine) as s:
        frames = s.exec(select(Frame).where(Frame.episode_id == ep_id).order_by(Frame.index)).all()
    assert len(frames) == len(handed_on) > 2
    assert frames[-1].reset, "driving straight for 30 simulated seconds never fell into the pit"
    start, *driven, fell, reset = frames
    settle = SimCfg().settle_s  # a run starts once the robot has settled on its wheels
    assert start.reset and start.t == pytest.approx(settle)
    assert fell.falling and not fell.reset
    assert not any(f.reset or f.falling for f in driven)
    period = w.sim.control_period_s
    gaps = [b.t - a.t for a, b in pairwise([start, *driven, fell])]
    assert gaps == pytest.approx([period] * len(gaps))
    assert reset.t - fell.t == pytest.approx(settle)
    assert reset.x > 0.2 + 0.8, "the supervisor put the robot down past the pit"
