"""Live demo: a model drives; holding a key takes over, and the takeover is an episode."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import Engine
from sqlmodel import Session, select

from rdlnav.data import Episode, Frame, make_engine
from rdlnav.learning import AutoencoderCfg, TrainCfg, train
from rdlnav.live import LiveCfg, LiveSession
from rdlnav.live import commands as cmd
from tests.conftest import record_demos, write_world


@pytest.fixture
def model_session(tmp_path: Path, db_url: str) -> Iterator[tuple[LiveSession, str, Engine]]:
    """A live session on a tiny world, and a small SDL model trained on recorded drives."""
    world, db, models = write_world(tmp_path), db_url, tmp_path / "m"
    record_demos(db, world)
    engine = make_engine(db)
    model = train(
        TrainCfg(controller="sdl", autoencoder=AutoencoderCfg(epochs=5)),
        engine=engine,
        models_dir=models,
    )
    live = LiveSession(LiveCfg(world=str(world)), engine=engine, models_dir=models)
    live.start()
    yield live, model.id, engine
    live.stop()


def test_takeover_is_recorded_as_an_intervention_episode(
    model_session: tuple[LiveSession, str, Engine],
) -> None:
    live, model_id, engine = model_session
    live.call(cmd.SetDriver(driver=f"model:{model_id}"))
    time.sleep(0.9)
    assert live.state["driver"] == f"model:{model_id}" and not live.state["takeover"]
    live.call(cmd.Key(key="left", down=True))
    time.sleep(1.3)
    held = live.state
    live.call(cmd.Key(key="left", down=False))
    time.sleep(1.0)  # the model resumes at the next control step
    after = live.state
    assert held["takeover"] and held["command"] == 30 and held["intervention"] is not None
    assert after["driver"] == f"model:{model_id}" and not after["takeover"]
    assert after["intervention"] is None, "the takeover episode closes when the model resumes"
    live.stop()  # flush the recorders before reading the database
    with Session(engine) as s:
        ep = s.get(Episode, held["intervention"])
        commands = s.exec(select(Frame.command).where(Frame.episode_id == ep.id)).all()
    assert ep.status == "complete" and ep.tags == ["intervention", f"model:{model_id}"]
    assert 2 <= len(commands) <= 5 and set(commands) == {30.0}


def test_silent_tab_ends_a_takeover_but_the_model_drives_on(
    model_session: tuple[LiveSession, str, Engine],
) -> None:
    live, model_id, _ = model_session
    live.call(cmd.SetDriver(driver=f"model:{model_id}"))
    live.call(cmd.Key(key="left", down=True))
    time.sleep(0.5)
    assert live.state["takeover"]
    live.call(cmd.DeadMan())
    time.sleep(0.5)
    s = live.state
    assert s["keys"] == [] and not s["takeover"] and s["driving"]
    assert s["driver"] == f"model:{model_id}"
