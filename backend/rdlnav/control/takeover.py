"""When the privileged expert, watching a model drive, takes over, and when it hands back.

The gate sees what the model is about to do (its command for this step), what the noiseless
expert would do instead, and the world's ground truth. It takes over when the robot is in one
of these situations and the model is not correcting as the expert would (its command differs
from the expert's by more than `command_tol_deg` in the direction of the danger):
- pit: the line along the robot's heading after the model's command runs within
  `pit_margin_m` of a big pit's rim before `pit_ahead_m` past the rim, and the expert's
  command would clear it or differs from the model's;
- too_near: the wall is nearer than `near_m + near_margin_m` (the world's [failures] near_m)
  and the model turns away from it less than the expert;
- too_far: the wall is farther than `far_m - far_margin_m` (beside a pit, where the expert
  swings out itself, its own target plus the margin, at most far_m) and the model turns back
  towards it less than the expert;
- heading: the robot heads more than `heading_deg` off the route's direction and the model
  turns further off than the expert.
The expert never disagrees with itself, so a gate watching the noiseless expert never takes
over: each takeover is a state where the model's own choice would have led towards a failure.

It hands back, after holding at least `hold_steps`, once the situation is resolved with room to
spare: no pit on the line along the heading, and the expert no longer swerves for one (the pit
is behind); the wall distance `back_band_m` inside both limits; the heading within
`heading_back_deg` of the route's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from rdlnav.control.base import Controller
from rdlnav.control.expert import ExpertController
from rdlnav.sim import Observation

__all__ = ["GateMode", "GatedController", "Reason", "TakeoverCfg", "TakeoverGate"]

Reason = Literal["pit", "too_near", "too_far", "heading"]
GateMode = Literal["gated", "all"]


@dataclass(frozen=True, kw_only=True)
class TakeoverCfg:
    """The gate's thresholds; wall limits are margins inside the world's admissible band."""

    pit_ahead_m: float = 2.5
    pit_margin_m: float = 0.35  # the robot's half width (0.25 m) and a little room
    near_margin_m: float = 0.1
    far_margin_m: float = 0.3
    heading_deg: float = 75.0
    command_tol_deg: float = 10.0  # a model this close to the expert's command is correcting
    hold_steps: int = 8
    back_band_m: float = 0.15
    heading_back_deg: float = 45.0
    route_window_m: float = 1.0  # the route's direction is averaged over +-this


class TakeoverGate:
    """Decides, step by step, whether the expert drives instead of the model."""

    def __init__(self, expert: ExpertController, cfg: TakeoverCfg | None = None) -> None:
        self.expert = expert
        self.world = expert.world
        self.cfg = cfg or TakeoverCfg()
        pits = self.world.spec.terrain.pits
        self._pits = np.array([(p.x, p.y, p.radius) for p in pits]).reshape(-1, 3)
        self.reset()

    def reset(self) -> None:
        """A new episode: the model drives."""
        self.active = False
        self.reason: Reason | None = None
        self.held = 0

    def update(self, obs: Observation, model_command: float, expert_command: float) -> bool:
        """Whether the expert drives the step after `obs`, given both commands for it."""
        if not self.active:
            self.reason = self.trigger(obs, model_command, expert_command)
            self.active, self.held = self.reason is not None, 0
        elif self.held >= self.cfg.hold_steps and self.resolved(obs):
            self.active, self.reason = False, None
        if self.active:
            self.held += 1
        return self.active

    def trigger(self, obs: Observation, model: float, expert: float) -> Reason | None:
        """The first reason to take over from a model commanding `model` where the expert
        commands `expert` (degrees, + turns left, away from the wall), or None."""
        c, fail = self.cfg, self.world.spec.failures
        left_of_expert, right_of_expert = model > expert + c.command_tol_deg, (
            model < expert - c.command_tol_deg
        )
        yaw = obs.pose.yaw_deg
        if self.pit_ahead(obs, yaw + model) and (
            not self.pit_ahead(obs, yaw + expert) or abs(model - expert) > c.command_tol_deg
        ):
            return "pit"
        if obs.wall_distance_m < fail.near_m + c.near_margin_m and right_of_expert:
            return "too_near"
        if obs.wall_distance_m > self.far_limit(obs.route_s) and left_of_expert:
            return "too_far"
        error = self.heading_error(obs)
        if (error > c.heading_deg and left_of_expert) or (
            error < -c.heading_deg and right_of_expert
        ):
            return "heading"
        return None

    def resolved(self, obs: Observation) -> bool:
        """Whether every trigger is clear with room to spare: the expert may hand back."""
        c, fail = self.cfg, self.world.spec.failures
        base = self.world.spec.route.desired_offset_m
        pit_clear = not self.pit_ahead(obs, obs.pose.yaw_deg) and (
            self.expert.target_offset(obs.route_s) <= base + 1e-9
        )
        near_ok = obs.wall_distance_m >= fail.near_m + c.near_margin_m + c.back_band_m
        far_ok = obs.wall_distance_m <= self.far_limit(obs.route_s) - c.back_band_m
        heading_ok = abs(self.heading_error(obs)) <= c.heading_back_deg
        return pit_clear and near_ok and far_ok and heading_ok

    def far_limit(self, route_s: float) -> float:
        """The wall distance beyond which the gate takes over at arc length `route_s`."""
        far_m = self.world.spec.failures.far_m
        swing = min(far_m, self.expert.target_offset(route_s) + self.cfg.far_margin_m)
        return max(far_m - self.cfg.far_margin_m, swing)

    def heading_error(self, obs: Observation) -> float:
        """The robot's heading minus the route's direction, in degrees within (-180, 180]."""
        route = self.world.route.heading_at(obs.route_s, window_m=self.cfg.route_window_m)
        return (obs.pose.yaw_deg - math.degrees(route) + 180) % 360 - 180

    def pit_ahead(self, obs: Observation, heading_deg: float) -> bool:
        """Whether the line from the robot along `heading_deg` meets a big pit soon."""
        if not len(self._pits):
            return False
        u = np.array([math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))])
        rel = self._pits[:, :2] - np.array([obs.pose.x, obs.pose.y])
        radius = self._pits[:, 2]
        along = rel @ u
        across = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
        within = radius + self.cfg.pit_margin_m
        on_line = (along >= -within) & (along <= radius + self.cfg.pit_ahead_m)
        return bool(np.any(on_line & (across < within)))


class GatedController:
    """A model drives while the expert watches.

    "gated": the gate hands the wheel to the expert when it judges the model is about to fail
    (`expert_driving` says so after each act). "all": the model drives every step and the
    expert only labels (plain DAgger). Either way both see every observation, so the model's
    memory and the expert's habits follow the drive.
    """

    name = "gated"

    def __init__(
        self,
        model: Controller,
        expert: ExpertController,
        *,
        mode: GateMode = "gated",
        cfg: TakeoverCfg | None = None,
    ) -> None:
        self.model, self.expert, self.mode = model, expert, mode
        self.gate = TakeoverGate(expert, cfg)
        self.reset()

    def reset(self) -> None:
        self.model.reset()
        self.expert.reset()
        self.gate.reset()
        self.expert_driving = False
        self.model_command = self.expert_command = 0.0

    def act(self, obs: Observation) -> float:
        self.model_command = self.model.act(obs)
        self.expert_command = self.expert.act(obs)
        self.expert_driving = self.mode == "gated" and self.gate.update(
            obs, self.model_command, self.expert_command
        )
        return self.expert_command if self.expert_driving else self.model_command
