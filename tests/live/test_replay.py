"""Replay: recorded poses shown at the control period, blended between, ending on the last."""

from __future__ import annotations

import numpy as np
import pytest

from rdlnav.live.commands import Replay
from rdlnav.live.errors import SessionError
from rdlnav.live.replay import Playback


def _qpos(x: float, quat: tuple[float, float, float, float]) -> list[float]:
    return [x, 0.0, 0.1, *quat]


def test_an_episode_of_one_frame_cannot_be_replayed() -> None:
    with pytest.raises(SessionError, match="episode 7 has fewer than two frames"):
        Playback.of(Replay(episode_id=7, world="w", qpos=[_qpos(0, (1, 0, 0, 0))]))


def test_poses_are_blended_between_steps_and_the_last_one_ends_it() -> None:
    turned = (np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4))  # 90 degrees about z
    qpos = [_qpos(0.0, (1, 0, 0, 0)), _qpos(1.0, turned), _qpos(3.0, turned)]
    p = Playback.of(Replay(episode_id=1, world="w", qpos=qpos))
    pose, over = p.advance(0.2, control_period_s=0.4)  # halfway through the first step
    assert not over and pose[0] == pytest.approx(0.5)
    assert np.linalg.norm(pose[3:7]) == pytest.approx(1.0), "the blended quaternion is a unit"
    assert pose[6] == pytest.approx(np.sin(np.pi / 8), abs=0.02)
    pose, over = p.advance(0.4, control_period_s=0.4)  # halfway through the second
    assert not over and pose[0] == pytest.approx(2.0)
    pose, over = p.advance(0.2, control_period_s=0.4)
    assert over and pose[0] == 3.0
