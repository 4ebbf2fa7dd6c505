"""The low-level heading controller of the skid-steer robot.

A command is a change of heading in degrees for one control step: at the start of the step the
target heading becomes the current heading plus the command. Between control steps, at the
rate of 100 Hz, a proportional controller turns the heading error into a yaw rate, and the yaw
rate into left and right wheel speeds around the constant forward speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["DriveCfg", "HeadingController", "wrap_angle"]


def wrap_angle(a: float) -> float:
    """An angle in radians wrapped to (-pi, pi]."""
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True, kw_only=True)
class DriveCfg:
    """Forward speed and heading-loop gains (top speed of a Pioneer 3-AT is 0.7 m/s)."""

    speed_mps: float = 0.4
    wheel_radius_m: float = 0.1075
    track_m: float = 0.4
    # Skid-steer wheels slip sideways in a turn, so the effective track is wider than the
    # geometric one; the proportional loop absorbs the rest.
    slip_factor: float = 3.0
    kp: float = 14.0
    max_yaw_rate: float = 3.5


class HeadingController:
    """Holds the target heading; gives wheel angular velocities (left, right) for a yaw."""

    def __init__(self, cfg: DriveCfg) -> None:
        self.cfg = cfg
        self.target_yaw = 0.0
        self.moving = True

    def set_target(self, yaw: float) -> None:
        self.target_yaw = wrap_angle(yaw)

    def wheel_speeds(self, yaw: float) -> tuple[float, float]:
        """Wheel angular velocities in rad/s for the left and right side."""
        c = self.cfg
        if not self.moving:
            return 0.0, 0.0
        rate = max(-c.max_yaw_rate, min(c.max_yaw_rate, c.kp * wrap_angle(self.target_yaw - yaw)))
        half = rate * c.track_m * c.slip_factor / 2
        return (c.speed_mps - half) / c.wheel_radius_m, (c.speed_mps + half) / c.wheel_radius_m
