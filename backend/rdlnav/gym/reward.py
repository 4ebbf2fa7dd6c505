"""The environment's reward: progress along the route in metres, less a penalty per failure.

The paper trains by imitation and defines no reward; this one is ours, kept simple so that a
reinforcement-learning baseline has something to climb. Each penalty is paid once per control
step in which its failure flag holds on the observation the step ends in.
"""

from __future__ import annotations

from dataclasses import dataclass

from rdlnav.sim import FAILURE_KEYS, Observation

__all__ = ["RewardCfg", "route_progress_m", "step_reward"]


@dataclass(frozen=True, kw_only=True)
class RewardCfg:
    """Weights of the reward: metres of progress, and the penalty of each failure flag."""

    progress_per_m: float = 1.0
    no_visible_trajectory: float = 0.05
    lost_trajectory: float = 5.0
    falling: float = 5.0
    too_near_wall: float = 0.1
    too_far_wall: float = 0.1

    def penalty(self, obs: Observation) -> float:
        """The sum of the penalties of the failures that hold on `obs`."""
        flags = obs.failures.as_dict()
        return sum(getattr(self, key) for key in FAILURE_KEYS if flags[key])


def route_progress_m(before: Observation, after: Observation, route_length_m: float) -> float:
    """Signed metres along the closed route from `before` to `after`; 0 when the supervisor
    carried the robot (a reset is no progress the robot drove)."""
    if after.reset:
        return 0.0
    half = route_length_m / 2
    return (after.route_s - before.route_s + half) % route_length_m - half


def step_reward(
    cfg: RewardCfg, before: Observation, after: Observation, route_length_m: float
) -> float:
    """The reward of the control step from `before` to `after`."""
    progress = route_progress_m(before, after, route_length_m)
    return cfg.progress_per_m * progress - cfg.penalty(after)
