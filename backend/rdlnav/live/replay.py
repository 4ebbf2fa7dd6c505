"""Replay: a recorded episode shown in the 3D view from its recorded poses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rdlnav.live.commands import Replay
from rdlnav.live.errors import SessionError

__all__ = ["Playback"]


@dataclass(kw_only=True)
class Playback:
    """An episode being replayed: its recorded poses (one a control step) and the time shown."""

    episode_id: int
    qpos: np.ndarray
    t: float = 0.0

    @classmethod
    def of(cls, command: Replay) -> Playback:
        """The playback a Replay command asks for; SessionError if it has too few frames."""
        if len(command.qpos) < 2:
            raise SessionError(f"episode {command.episode_id} has fewer than two frames")
        return cls(episode_id=command.episode_id, qpos=np.asarray(command.qpos))

    def advance(self, dt: float, control_period_s: float) -> tuple[np.ndarray, bool]:
        """The pose to show `dt` seconds later, and whether that is the episode's last.

        Recorded poses are shown at the control period and interpolated between.
        """
        self.t += dt
        pos = self.t / control_period_s
        k = int(pos)
        q = self.qpos
        if k >= len(q) - 1:
            return q[-1], True
        frac = pos - k
        blend = q[k] * (1 - frac) + q[k + 1] * frac
        quat = blend[3:7]
        blend[3:7] = quat / np.linalg.norm(quat)
        return blend, False
