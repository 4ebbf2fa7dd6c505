"""What the live session holds about the world it has loaded, and the robot's run in it."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from rdlnav.control import Controller
from rdlnav.learning.drivers import MODEL_PREFIX
from rdlnav.live.replay import Playback
from rdlnav.sim import FailureCounts, Observation, Simulation
from rdlnav.world import BuiltWorld

__all__ = ["Run", "WorldState"]


@dataclass(kw_only=True)
class Run:
    """The robot's run from one start pose: the step under way, its counts, trail and pace."""

    start_index: int
    obs: Observation  # what the robot saw at the start of the current control step
    trail: deque[tuple[float, float, float]]
    in_step: bool = False
    elapsed: float = 0.0  # simulated seconds into the current control step
    steps: int = 0
    counts: FailureCounts = field(default_factory=FailureCounts)
    last_trail_t: float = -math.inf
    rt_window: deque[tuple[float, float]] = field(default_factory=deque)  # (wall, sim) times
    frame_due: float = 0.0  # simulated seconds until the camera view is rendered again


@dataclass(kw_only=True)
class WorldState:
    """A loaded world: its simulation, who drives it, a replay if one is shown, and the run."""

    world: BuiltWorld
    sim: Simulation
    controller: Controller
    run: Run
    driver_name: str = "keyboard"
    running: bool = False
    step_by_human: bool = False  # a person holds a key while a model drives this step
    replay: Playback | None = None

    @property
    def model_driving(self) -> bool:
        """A learned model drives (a held key may be taking over from it)."""
        return self.driver_name.startswith(MODEL_PREFIX)

    def is_world(self, name: str) -> bool:
        """Whether `name` (a world name or a world file's path) names the world loaded."""
        path = self.world.path
        return name == self.world.spec.name or (
            path is not None and Path(name).resolve() == path.resolve()
        )
