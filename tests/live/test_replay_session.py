"""A replay in the live session: the state says where it is, and pausing or driving ends it."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rdlnav.data import make_engine
from rdlnav.live import LiveCfg, LiveSession
from rdlnav.live import commands as cmd
from tests.conftest import write_world


@pytest.fixture
def live(tmp_path: Path) -> Iterator[LiveSession]:
    session = LiveSession(
        LiveCfg(world=str(write_world(tmp_path))),
        engine=make_engine(tmp_path / "r.db"),
        models_dir=tmp_path / "m",
    )
    session.start()
    yield session
    session.stop()


def _until(live: LiveSession, ready: Callable[[dict[str, Any]], bool], timeout: float = 30) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if ready(state := live.state):
            return state
        time.sleep(0.01)
    raise AssertionError(f"the state never got there: {live.state}")


def _straight_run(live: LiveSession, frames: int, step_m: float) -> list[list[float]]:
    """Recorded poses of a robot moving `step_m` along x each control step from where it is."""
    q0 = np.array(live.sim.data.qpos, dtype=float)
    return [(q0 + np.eye(len(q0))[0] * step_m * k).tolist() for k in range(frames)]


def test_the_state_follows_a_replay_and_it_ends_at_its_last_pose(live: LiveSession) -> None:
    period = live.state["control_period_s"]
    qpos = _straight_run(live, frames=4, step_m=0.2)
    frame0 = live.frame.version
    live.call(cmd.Replay(episode_id=9, world=live.state["world"], qpos=qpos))
    s = _until(live, lambda s: s["replay"] is not None and s["replay"]["frame"] >= 2)
    assert s["replaying"] == 9 and not s["driving"]
    assert s["replay"]["episode_id"] == 9 and s["replay"]["frames"] == 4
    assert s["replay"]["seconds"] == pytest.approx(3 * period)
    assert s["speed_mps"] == pytest.approx(0.2 / period, rel=1e-3), "the replayed speed"
    assert live.frame.version > frame0, "the cameras show the replayed robot's view"
    s = _until(live, lambda s: s["replay"] is None)
    assert s["replaying"] is None and s["speed_mps"] < 0.05


@pytest.mark.parametrize("ending", ["pause", "start", "expert"])
def test_pausing_or_driving_ends_a_replay_at_the_start_pose(
    live: LiveSession, ending: str
) -> None:
    start = live.state["pose"]
    qpos = _straight_run(live, frames=200, step_m=0.05)
    live.call(cmd.Replay(episode_id=3, world=live.state["world"], qpos=qpos))
    _until(live, lambda s: s["replay"] is not None and s["pose"]["x"] > start["x"] + 0.05)
    command = cmd.SetDriver(driver="expert") if ending == "expert" else cmd.Action(kind=ending)
    live.call(command)
    s = live.state
    assert s["replay"] is None and s["replaying"] is None
    assert s["driving"] is (ending != "pause")
    assert s["pose"]["x"] == pytest.approx(start["x"], abs=0.05), "back at the start pose"
