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

    @property
    def frames(self) -> int:
        """How many recorded poses the episode has."""
        return len(self.qpos)

    def frame(self, control_period_s: float) -> int:
        """The recorded pose shown now (or last passed), counting from 0."""
        return min(int(self.t / control_period_s), self.frames - 1)

    def speed_mps(self, control_period_s: float) -> float:
        """The replayed robot's ground speed now: its recorded travel over this control step."""
        k = min(self.frame(control_period_s), self.frames - 2)
        step = self.qpos[k + 1][:2] - self.qpos[k][:2]
        return float(np.hypot(*step)) / control_period_s

    def status(self, control_period_s: float) -> dict[str, int | float]:
        """Where the replay is, as the live state shows it."""
        return {
            "episode_id": self.episode_id,
            "frame": self.frame(control_period_s) + 1,
            "frames": self.frames,
            "t_s": round(self.t, 2),
            "seconds": round((self.frames - 1) * control_period_s, 2),
            "speed_mps": round(self.speed_mps(control_period_s), 3),
        }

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
