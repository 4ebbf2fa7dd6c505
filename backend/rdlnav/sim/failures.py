"""The paper's five failure counters, as per-step flags and run totals.

Thresholds come from the world file's [failures] table (defaults in world/spec.py):
- no_visible_trajectory: the guideline is found nowhere in the colour image.
- lost_trajectory: more than `lost_after_steps` consecutive no_visible_trajectory steps.
- falling: |roll| or |pitch| beyond `tilt_deg` (IMU), or the axle more than `fall_depth_m`
  below where the undisturbed ground would hold it (the robot is down in a pit).
- too_near_wall: the robot's centre closer to the wall than `near_m`; with the default 0.7 m
  the robot's right side (half width 0.25 m) reaches the guideline, which lies 0.45 m out.
- too_far_wall: farther from the wall than `far_m`.
Each flag counts once per control step in which it holds. A fall or a lost trajectory makes the
supervisor put the robot back on the route, so each of those counts once per event.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from rdlnav.world.spec import FailureSpec

__all__ = ["FAILURE_KEYS", "FailureCounts", "FailureFlags", "FailureMonitor"]

FAILURE_KEYS = (
    "no_visible_trajectory",
    "lost_trajectory",
    "falling",
    "too_near_wall",
    "too_far_wall",
)


@dataclass(frozen=True, kw_only=True)
class FailureFlags:
    """Which failures hold at one control step."""

    no_visible_trajectory: bool = False
    lost_trajectory: bool = False
    falling: bool = False
    too_near_wall: bool = False
    too_far_wall: bool = False

    @property
    def needs_reset(self) -> bool:
        """The supervisor must put the robot back on the route."""
        return self.falling or self.lost_trajectory

    def as_dict(self) -> dict[str, bool]:
        return asdict(self)


@dataclass(kw_only=True)
class FailureCounts:
    """Totals over a run, keyed like FAILURE_KEYS."""

    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FAILURE_KEYS, 0))

    def add(self, flags: FailureFlags) -> None:
        for key, value in flags.as_dict().items():
            self.counts[key] += int(value)

    def as_dict(self) -> dict[str, int]:
        return dict(self.counts)


class FailureMonitor:
    """Turns a robot state into failure flags; remembers the no-visible-trajectory streak."""

    def __init__(self, spec: FailureSpec) -> None:
        self.spec = spec
        self.invisible_streak = 0

    def reset(self) -> None:
        self.invisible_streak = 0

    def check(
        self,
        *,
        guideline_visible: bool,
        wall_distance_m: float,
        roll_deg: float,
        pitch_deg: float,
        axle_drop_m: float,
    ) -> FailureFlags:
        """Flags for one step. axle_drop_m: how far the axle is below its undisturbed height."""
        s = self.spec
        self.invisible_streak = 0 if guideline_visible else self.invisible_streak + 1
        lost = self.invisible_streak > s.lost_after_steps
        if lost:
            self.invisible_streak = 0
        falling = (
            abs(roll_deg) > s.tilt_deg
            or abs(pitch_deg) > s.tilt_deg
            or axle_drop_m > s.fall_depth_m
        )
        return FailureFlags(
            no_visible_trajectory=not guideline_visible,
            lost_trajectory=lost,
            falling=falling,
            too_near_wall=wall_distance_m < s.near_m,
            too_far_wall=wall_distance_m > s.far_m,
        )
