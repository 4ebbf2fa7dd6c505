"""The scripted expert: privileged ground truth in, the paper's three commands out.

It looks at a point `lookahead_m` ahead of the robot and keeps that point at the desired
distance from the wall; near a big pit on its path the desired distance grows until the robot
has passed it, so it swings out early and only comes back once clear. A pit off the path on
the outer side caps that swing while the robot is beside it or about to be: the expert waits
until it is past, then swings. It never turns more than `max_swing_deg` left of the route.
With `noise` > 0 it acts like a person with a joystick: late reactions, short drifts with the
wrong command, and the recoveries that follow, so that demonstrations cover mistakes and their
corrections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rdlnav.control.base import COMMANDS, CommandSet
from rdlnav.sim import Observation
from rdlnav.world import BuiltWorld

__all__ = ["ExpertCfg", "ExpertController"]


@dataclass(frozen=True, kw_only=True)
class ExpertCfg:
    """Gains and habits of the scripted expert; noise 0 is the clean ceiling."""

    lookahead_m: float = 1.3
    far_tolerance_m: float = 0.3
    near_tolerance_m: float = 0.2
    guard_m: float = 0.12
    pit_clearance_m: float = 0.55
    pit_approach_m: float = 3.2
    pit_exit_m: float = 1.0
    # An outer pit caps the swing from this far before its near rim until this far past its
    # far rim (m): a swing started in between would reach the outer pit's line beside it.
    outer_guard_ahead_m: float = 2.6
    outer_guard_behind_m: float = 0.6
    # Never turn more than this far left of the route's direction: a late swing out to a pit
    # target otherwise keeps turning left and spins the skid-steer robot in place.
    max_swing_deg: float = 60.0
    noise: float = 0.0
    delay_prob: float = 0.35
    drift_prob: float = 0.06
    drift_steps: tuple[int, int] = (2, 5)
    slip_prob: float = 0.02
    commands: CommandSet = COMMANDS

    def swerves_for(self, offset_m: float, radius_m: float, desired_offset_m: float) -> bool:
        """Does a pit this far from the wall reach into the band the robot drives in?

        The expert swings out round those; the others are outer pits, which only cap a swing.
        """
        return offset_m - radius_m - self.pit_clearance_m < desired_offset_m


@dataclass(frozen=True, kw_only=True)
class _Pit:
    s: float
    offset: float
    radius: float


class ExpertController:
    """Wall following with pit avoidance from the world's ground truth."""

    name = "expert"

    def __init__(self, world: BuiltWorld, cfg: ExpertCfg | None = None, *, seed: int = 0) -> None:
        self.world = world
        self.cfg = cfg or ExpertCfg()
        self._rng = np.random.default_rng(seed)
        pits = world.spec.terrain.pits
        if pits:
            s, d = world.route.project(np.array([(p.x, p.y) for p in pits]))
            self._pits = [
                _Pit(s=float(si), offset=float(di), radius=p.radius)
                for si, di, p in zip(s, d, pits, strict=True)
            ]
        else:
            self._pits = []
        self.reset()

    def reset(self) -> None:
        self.last_clean = 0.0
        self._prev = 0.0
        self._drift_left = 0
        self._drift_cmd = 0.0

    def _ahead(self, pit: _Pit, s: float) -> float:
        half = self.world.route.length / 2
        return (pit.s - s + half) % self.world.route.length - half

    def target_offset(self, s: float) -> float:
        """Desired distance from the wall at arc length s: wider beside a pit on the path."""
        c = self.cfg
        base = target = self.world.spec.route.desired_offset_m
        for pit in self._pits:
            ahead = self._ahead(pit, s)
            if not -(pit.radius + c.pit_exit_m) <= ahead <= c.pit_approach_m + pit.radius:
                continue
            if c.swerves_for(pit.offset, pit.radius, base):
                target = max(target, pit.offset + pit.radius + c.pit_clearance_m)
        return target

    def outer_cap(self, s: float) -> float:
        """The farthest from the wall the robot may go at s: short of an outer pit beside it."""
        c = self.cfg
        base = self.world.spec.route.desired_offset_m
        cap = math.inf
        for pit in self._pits:
            ahead = self._ahead(pit, s) - pit.radius  # to its near rim
            beside = -(2 * pit.radius + c.outer_guard_behind_m) <= ahead <= c.outer_guard_ahead_m
            if beside and not c.swerves_for(pit.offset, pit.radius, base):
                cap = min(cap, pit.offset - pit.radius - c.pit_clearance_m)
        return cap

    def clean_command(self, obs: Observation) -> float:
        """The command of the noiseless expert for this observation."""
        p = obs.pose
        return self.command_at(
            x=p.x,
            y=p.y,
            yaw_deg=p.yaw_deg,
            route_s=obs.route_s,
            wall_distance_m=obs.wall_distance_m,
        )

    def command_at(
        self, *, x: float, y: float, yaw_deg: float, route_s: float, wall_distance_m: float
    ) -> float:
        """The noiseless expert's command for a robot at (x, y) m heading `yaw_deg`, `route_s`
        m along the route and `wall_distance_m` from the wall."""
        c = self.cfg
        yaw = math.radians(yaw_deg)
        q = np.array([[x + c.lookahead_m * math.cos(yaw), y + c.lookahead_m * math.sin(yaw)]])
        s_q, d_q = self.world.route.project(q)
        own, cap = self.target_offset(route_s), self.outer_cap(route_s)
        target = min(max(own, self.target_offset(float(s_q[0]))), cap)
        error = float(d_q[0]) - target
        values = self.cfg.commands.values
        # Round convex corners wide: never turn towards the wall while already too close to it.
        own_error = wall_distance_m - min(own, cap)
        route_yaw = math.degrees(self.world.route.heading_at(route_s, window_m=0.5))
        swung_out = (yaw_deg - route_yaw + 180) % 360 - 180 >= c.max_swing_deg
        if own_error < -2 * c.guard_m:
            return self.cfg.commands.snap(0.0) if swung_out else max(values)
        if own_error < -c.guard_m and error > c.far_tolerance_m:
            return self.cfg.commands.snap(0.0)
        if error > c.far_tolerance_m:
            return min(values)
        if error < -c.near_tolerance_m:
            return self.cfg.commands.snap(0.0) if swung_out else max(values)
        return self.cfg.commands.snap(0.0)

    def act(self, obs: Observation) -> float:
        command = self.last_clean = self.clean_command(obs)
        if self.cfg.noise > 0:
            command = self._humanise(command)
        self._prev = command
        return command

    def _humanise(self, command: float) -> float:
        c, rng = self.cfg, self._rng
        if self._drift_left > 0:
            self._drift_left -= 1
            return self._drift_cmd
        if rng.random() < c.drift_prob * c.noise:
            others = [v for v in c.commands.values if v != command]
            self._drift_cmd = float(rng.choice(others))
            self._drift_left = int(rng.integers(c.drift_steps[0], c.drift_steps[1] + 1)) - 1
            return self._drift_cmd
        if command != self._prev and rng.random() < c.delay_prob * c.noise:
            return self._prev
        if rng.random() < c.slip_prob * c.noise:
            return float(rng.choice(c.commands.values))
        return command
