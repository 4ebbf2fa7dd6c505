"""A random-walk driver: frames for the autoencoder, which needs no steering labels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rdlnav.control.base import COMMANDS, CommandSet
from rdlnav.sim import Observation

__all__ = ["RandomWalkCfg", "RandomWalkController"]


@dataclass(frozen=True, kw_only=True)
class RandomWalkCfg:
    """Keep the previous command with probability p_keep, else draw one uniformly."""

    p_keep: float = 0.7
    commands: CommandSet = COMMANDS


class RandomWalkController:
    """Random commands with some persistence, so the robot wanders instead of jittering."""

    name = "random"

    def __init__(self, cfg: RandomWalkCfg | None = None, *, seed: int = 0) -> None:
        self.cfg = cfg or RandomWalkCfg()
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        self._prev = 0.0

    def reset(self) -> None:
        self._prev = 0.0

    def act(self, obs: Observation) -> float:
        if self._rng.random() >= self.cfg.p_keep:
            self._prev = float(self._rng.choice(self.cfg.commands.values))
        return self._prev
