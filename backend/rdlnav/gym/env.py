"""The wall-following task as a Gymnasium environment, driven through the same Simulation as
`rdlnav run`.

One `step` is one control step (0.4 s): the action becomes a heading change, and the simulation
runs it exactly as a headless drive does. When an observation shows a fall or a lost trajectory
the next step is the supervisor's (the action is not applied: the robot is put back on the
route, as in evaluation), unless `terminate_on_failure` ends the episode there instead. An
episode is truncated after `max_steps` control steps.

The failure totals in `info` count an observation's flags once an action has been chosen for
it, as `rdlnav run` does, so after N steps they equal `rdlnav run --steps N` from the same
start with the same driver. Only the thread that created the environment may use it (it owns
MuJoCo's state and a GL context).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.error import ClosedEnvironmentError, ResetNeeded

from rdlnav.control import COMMANDS, ExpertController
from rdlnav.gym.reward import RewardCfg, step_reward
from rdlnav.gym.spaces import far_plane_m, observation_space, to_observation
from rdlnav.sim import FailureCounts, Observation, SimCfg, Simulation
from rdlnav.world import BuiltWorld, load_world

__all__ = ["WallFollowEnv"]

Action = np.int64 | np.ndarray
ObsDict = dict[str, np.ndarray]


@dataclass(kw_only=True)
class _Episode:
    """What one episode has added up so far."""

    start: int = 0
    steps: int = 0
    distance_m: float = 0.0
    failures: FailureCounts = field(default_factory=FailureCounts)


class WallFollowEnv(gymnasium.Env[ObsDict, Action]):
    """Follow the wall, keep the guideline in view, stay out of the pits."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        world: str | Path | BuiltWorld = "train",
        *,
        continuous: bool = False,
        max_steps: int = 1800,
        terminate_on_failure: bool = False,
        reward: RewardCfg | None = None,
        sim: SimCfg | None = None,
        render_mode: str | None = None,
    ) -> None:
        """Load the world and build the simulation (its renderer included).

        Args:
            world: a world name in worlds/, a world file, or a loaded world.
            continuous: a Box action in degrees instead of the three commands.
            terminate_on_failure: end the episode on a fall or a lost trajectory instead of
                letting the supervisor put the robot back on the route.
        """
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps <= 0:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        self.world = world if isinstance(world, BuiltWorld) else load_world(world)
        self.continuous = continuous
        self.max_steps = max_steps
        self.terminate_on_failure = terminate_on_failure
        self.reward_cfg = reward or RewardCfg()
        self.render_mode = render_mode
        self.sim = Simulation(self.world, sim)
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.sim.control_period_s}
        self.expert = ExpertController(self.world)
        self.observation_space = observation_space(self.sim)
        self.action_space = _action_space(continuous)
        self._far_m = far_plane_m(self.sim)
        self._episode = _Episode()
        self._obs: Observation | None = None
        self._closed = False

    @property
    def sim_observation(self) -> Observation:
        """The simulation's Observation behind the latest observation (what a Controller reads)."""
        return self._require_obs()

    def action_of(self, command_deg: float) -> Action:
        """This environment's action for a heading change: the nearest command (discrete), or
        the command clipped to the command range (continuous)."""
        if self.continuous:
            return np.array([COMMANDS.clip(command_deg)], dtype=np.float32)
        return np.int64(COMMANDS.values.index(COMMANDS.snap(command_deg)))

    def command_of(self, action: Action) -> float:
        """The heading change in degrees an action stands for; ValueError for one that is not
        an action of this environment."""
        if self.continuous:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
            if a.size != 1 or not np.isfinite(a[0]):
                raise ValueError(f"action must be one finite number of degrees, got {action!r}")
            return COMMANDS.apply(float(a[0]), "continuous")
        if isinstance(action, bool | np.bool_) or not self.action_space.contains(action):
            raise ValueError(
                f"action must be 0, 1 or 2 (an index into {COMMANDS.values}), got {action!r}"
            )
        return COMMANDS.values[int(action)]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsDict, dict[str, Any]]:
        """Start an episode on a start pose: `options={"start": i}`, else one drawn from the
        seeded generator."""
        self._check_open()
        super().reset(seed=seed)
        start = self._start(options or {})
        self._obs = self.sim.reset(start)
        self._episode = _Episode(start=start)
        return to_observation(self._obs, self._far_m), self._info(self._obs)

    def step(self, action: Action) -> tuple[ObsDict, SupportsFloat, bool, bool, dict[str, Any]]:
        """Run one control step with the action's heading change."""
        before = self._require_obs()
        command = self.command_of(action)
        ep = self._episode
        ep.failures.add(before.failures)
        after = self.sim.step(command)
        ep.steps += 1
        if not after.reset:
            ep.distance_m += math.hypot(after.pose.x - before.pose.x, after.pose.y - before.pose.y)
        self._obs = after
        reward = step_reward(self.reward_cfg, before, after, self.world.route.length)
        terminated = self.terminate_on_failure and after.failures.needs_reset
        truncated = ep.steps >= self.max_steps
        info = self._info(after) | {"command": command, "recovered": after.reset}
        return to_observation(after, self._far_m), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """The camera's colour image of the latest observation (render_mode "rgb_array")."""
        if self.render_mode is None:
            return None
        return self._require_obs().rgb.copy()

    def close(self) -> None:
        """Free the renderer; a closed environment refuses reset and step."""
        if not self._closed:
            self.sim.close()
            self._closed = True
            self._obs = None

    def _start(self, options: dict[str, Any]) -> int:
        unknown = sorted(set(options) - {"start"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}: the only option is 'start'")
        n = len(self.world.spec.starts)
        if "start" not in options:
            return int(self.np_random.integers(n))
        start = options["start"]
        if isinstance(start, bool) or not isinstance(start, int | np.integer):
            raise ValueError(f"options['start'] must be an integer, got {start!r}")
        if not 0 <= start < n:
            raise ValueError(
                f"options['start'] is {start}, but world {self.world.spec.name!r} has "
                f"{n} start pose(s): 0 to {n - 1}"
            )
        return int(start)

    def _info(self, obs: Observation) -> dict[str, Any]:
        ep = self._episode
        expert = self.expert.clean_command(obs)
        return {
            "step": ep.steps,
            "start": ep.start,
            "failures": obs.failures.as_dict(),
            "failure_totals": ep.failures.as_dict(),
            "distance_m": ep.distance_m,
            "route_s": obs.route_s,
            "wall_distance_m": obs.wall_distance_m,
            "expert_command": expert,
            "expert_action": self.action_of(expert),
        }

    def _check_open(self) -> None:
        if self._closed:
            raise ClosedEnvironmentError("the environment is closed")

    def _require_obs(self) -> Observation:
        self._check_open()
        if self._obs is None:
            raise ResetNeeded("call reset() before step() or render()")
        return self._obs


def _action_space(continuous: bool) -> spaces.Space:
    """Three commands by index, or a heading change in degrees within the command range."""
    if continuous:
        lo, hi = min(COMMANDS.values), max(COMMANDS.values)
        return spaces.Box(np.float32(lo), np.float32(hi), (1,), np.float32)
    return spaces.Discrete(len(COMMANDS.values))
