"""The live session's loop: driver names it cannot use, and callers that stop waiting."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from rdlnav.data import make_engine
from rdlnav.live import LiveCfg, LiveSession, SessionError
from rdlnav.live import commands as cmd
from rdlnav.world import WorldFileError
from tests.conftest import TINY_WORLD, write_world


@pytest.fixture
def live(tmp_path: Path, db_url: str) -> Iterator[LiveSession]:
    session = LiveSession(
        LiveCfg(world=str(write_world(tmp_path))),
        engine=make_engine(db_url),
        models_dir=tmp_path / "m",
    )
    session.start()
    yield session
    session.stop()


def test_a_driver_it_cannot_use_is_refused_with_the_reason(live: LiveSession) -> None:
    with pytest.raises(SessionError, match="unknown driver 'nope': choose one of keyboard"):
        live.call(cmd.SetDriver(driver="nope"))
    with pytest.raises(SessionError, match="no model 'missing'"):
        live.call(cmd.SetDriver(driver="model:missing"))
    assert live.state["driver"] == "keyboard" and not live.state["driving"]
    live.call(cmd.SetDriver(driver="expert"))
    assert live.state["driver"] == "expert" and live.state["driving"]


def test_a_driver_with_a_world_switches_world_and_driver_in_one_step(
    live: LiveSession, tmp_path: Path
) -> None:
    other = tmp_path / "other"
    other.mkdir()
    path = write_world(other, text=TINY_WORLD.format(extra_terrain="").replace("tiny", "other"))
    version = live.world_version
    live.call(cmd.SetDriver(driver="expert", world=str(path)))
    s = live.state
    assert s["world"] == "other" and s["driver"] == "expert" and s["driving"]
    assert live.world_version == version + 1
    live.call(cmd.SetDriver(driver="keyboard", world=str(path)))
    assert live.world_version == version + 1, "the world it is on is not loaded again"
    with pytest.raises(WorldFileError, match="nowhere"):
        live.call(cmd.SetDriver(driver="expert", world=str(tmp_path / "nowhere.toml")))
    assert live.alive and live.state["world"] == "other" and live.state["driver"] == "keyboard"


def test_a_caller_that_stops_waiting_does_not_stop_the_simulation(live: LiveSession) -> None:
    gone = live.submit(cmd.SetDriver(driver="nope"))  # would fail: its answer finds no one
    assert gone.reply.cancel()
    left = live.submit(cmd.Action(kind="start"))
    assert left.reply.cancel()
    time.sleep(0.3)
    assert live.alive
    live.call(cmd.Action(kind="pause"))
    assert live.state["driving"] is False


def test_a_listener_hears_each_publish_and_one_that_fails_stops_nothing(
    live: LiveSession,
) -> None:
    heard: list[list[str]] = []

    def fail() -> None:
        raise RuntimeError("a listener's own bug")

    remove_fail = live.on_publish(fail)
    remove = live.on_publish(lambda: heard.append(live.state["keys"]))
    live.call(cmd.Key(key="left", down=True))
    assert heard and heard[-1] == ["left"], "the listener hears the state with the key"
    remove()
    remove_fail()
    n = len(heard)
    time.sleep(0.2)
    assert live.alive and len(heard) == n


def test_commands_never_run_the_simulation_ahead_of_the_wall_clock(live: LiveSession) -> None:
    # A command runs the next tick at once, but never more than one tick early: a burst of
    # keys must not fast-forward the robot.
    live.call(cmd.Action(kind="start"))
    wall0, sim0 = time.monotonic(), live.state["t"]
    for i in range(100):
        live.call(cmd.Key(key="left", down=i % 2 == 0))
    sim, wall = live.state["t"] - sim0, time.monotonic() - wall0
    tick = live.cfg.tick_s
    assert sim <= wall + 2 * tick + 0.002, f"{sim:.3f} simulated s in {wall:.3f} s"
