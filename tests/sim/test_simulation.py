"""The robot: heading commands, rough ground, pits, and the supervisor's reset."""

from __future__ import annotations

import pytest

from rdlnav.sim import Simulation
from rdlnav.world import load_world
from tests.conftest import TINY_WORLD, write_world


def _dyaw(a: float, b: float) -> float:
    return (b - a + 180) % 360 - 180


@pytest.mark.parametrize("command", [30.0, -20.0, 0.0])
def test_heading_change_per_control_step(tiny_world, command: float) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    obs = sim.reset(0)
    nxt = sim.step(command)
    assert _dyaw(obs.pose.yaw_deg, nxt.pose.yaw_deg) == pytest.approx(command, abs=4.0)
    # Skid-steer wheels scrub in a turn, so the robot slows while turning.
    assert nxt.speed_mps == pytest.approx(0.4, abs=0.05) if command == 0 else nxt.speed_mps > 0.2
    assert nxt.t - obs.t == pytest.approx(0.4)
    sim.close()


def test_drives_over_small_holes_and_falls_into_big_pits(tmp_path) -> None:  # noqa: ANN001
    # Start s = 1.0 at (-3, 4.95) heading +x; holes then a pit straight ahead.
    holes = ", ".join(f"{{x = {x}, y = 4.95, radius = 0.2, depth = 0.09}}" for x in (-2.2, -1.6))
    extra = f"holes = [{holes}]\npits = [{{x = 0.2, y = 4.95, radius = 0.8, depth = 0.7}}]"
    sim = Simulation(load_world(write_world(tmp_path, extra)))
    obs = sim.reset(0)
    falls_at = None
    for k in range(20):
        obs = sim.step(0.0)
        if obs.pose.x < -1.2:
            assert not obs.failures.falling, "a small hole must not tip the robot over"
        if obs.failures.falling:
            falls_at = k
            break
    assert falls_at is not None, "driving straight into a big pit must be a fall"
    back = sim.step(0.0)
    assert back.reset and not back.failures.falling
    assert back.pose.x > 0.2 + 0.8, "the supervisor puts the robot down past the pit"
    sim.close()


def test_steep_slope_loses_balance(tmp_path) -> None:  # noqa: ANN001
    extra = "hills = [{x = 0.0, y = 5.5, radius = 1.2, height = 1.5}]"
    sim = Simulation(load_world(write_world(tmp_path, extra)))
    obs = sim.reset(0)
    for _ in range(25):
        obs = sim.step(0.0)
        if obs.failures.falling:
            break
    assert obs.failures.falling
    sim.close()


def test_a_lost_robot_goes_back_where_it_last_saw_the_guideline(tmp_path) -> None:  # noqa: ANN001
    """Not to the route point nearest to where it wandered: that would skip route it never
    drove, and the pits on it."""
    text = TINY_WORLD.format(extra_terrain="") + "[failures]\nlost_after_steps = 12\n"
    sim = Simulation(load_world(write_world(tmp_path, text=text)))
    obs = sim.reset(0)  # s = 1.0 at (-3, 4.95), heading +x along the wall
    seen_s = obs.route_s
    # It turns 60 degrees away from the wall and drives on, out of sight of the guideline,
    # along the route as well as away from it.
    for command in [30.0, 30.0] + [0.0] * 20:
        obs = sim.step(command)
        if obs.features.guideline_visible:
            seen_s = obs.route_s
        if obs.failures.lost_trajectory:
            break
    assert obs.failures.lost_trajectory
    assert obs.route_s - seen_s > 0.8, "it got on along the route while lost"
    back = sim.step(0.0)
    assert back.reset and back.features.guideline_visible
    assert back.route_s == pytest.approx(seen_s + 2.0, abs=0.3)
    sim.close()
