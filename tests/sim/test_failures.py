"""Failure flags and the lost-trajectory streak."""

from __future__ import annotations

from rdlnav.sim import FailureCounts, FailureMonitor
from rdlnav.world.spec import FailureSpec

OK = dict(guideline_visible=True, wall_distance_m=1.0, roll_deg=0.0, pitch_deg=0.0, axle_drop_m=0.0)


def test_band_and_balance_thresholds() -> None:
    m = FailureMonitor(FailureSpec())
    assert not any(m.check(**OK).as_dict().values())
    assert m.check(**OK | {"wall_distance_m": 0.5}).too_near_wall
    assert m.check(**OK | {"wall_distance_m": -0.2}).too_near_wall  # behind the wall line
    assert m.check(**OK | {"wall_distance_m": 3.0}).too_far_wall
    assert m.check(**OK | {"roll_deg": -45.0}).falling
    assert m.check(**OK | {"pitch_deg": 41.0}).needs_reset
    assert m.check(**OK | {"axle_drop_m": 0.4}).falling
    assert not m.check(**OK | {"axle_drop_m": 0.08}).falling  # a small hole


def test_lost_after_more_than_threshold_invisible_steps() -> None:
    m = FailureMonitor(FailureSpec(lost_after_steps=110))
    counts = FailureCounts()
    flags = [m.check(**OK | {"guideline_visible": False}) for _ in range(111)]
    for f in flags:
        counts.add(f)
    assert [f.lost_trajectory for f in flags].index(True) == 110
    assert counts.as_dict()["no_visible_trajectory"] == 111
    assert counts.as_dict()["lost_trajectory"] == 1
    m.check(**OK)
    assert m.invisible_streak == 0
