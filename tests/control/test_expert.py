"""The scripted expert and the random walk emit only the paper's commands."""

from __future__ import annotations

from rdlnav.control import COMMANDS, ExpertCfg, ExpertController, RandomWalkController, rollout
from rdlnav.sim import Simulation


def test_expert_keeps_the_band_on_the_tiny_world(tiny_world) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    commands = []
    result = rollout(
        sim, ExpertController(tiny_world), steps=120, on_step=lambda o, c: commands.append(c)
    )
    assert set(commands) <= set(COMMANDS.values) and len(set(commands)) == 3
    f = result.failures.as_dict()
    assert f["falling"] == 0 and f["lost_trajectory"] == 0 and f["too_near_wall"] <= 2
    assert result.distance_m > 0.85 * 120 * 0.4 * 0.4  # steps x period x speed
    sim.close()


def test_noisy_expert_makes_and_fixes_mistakes(tiny_world) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    clean, noisy = ExpertController(tiny_world), ExpertController(tiny_world, ExpertCfg(noise=1.0))
    disagree = []
    rollout(
        sim, noisy, steps=150, on_step=lambda o, c: disagree.append(c != clean.clean_command(o))
    )
    assert 0.05 < sum(disagree) / len(disagree) < 0.5
    sim.close()


def test_random_walk_is_seeded(tiny_world) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    runs = []
    for _ in range(2):
        cmds: list[float] = []
        rollout(
            sim,
            RandomWalkController(seed=3),
            steps=30,
            on_step=lambda o, c, out=cmds: out.append(c),
        )
        runs.append(cmds)
    assert runs[0] == runs[1] and set(runs[0]) <= set(COMMANDS.values)
    sim.close()


# The tiny world's first straight runs along y = 4 from x = -4 to 4; the robot starts at
# s = 1 (x = -3), 0.95 m from the wall. An outer pit beside the path at x = -2, then a pit on
# the path at x = 2.4 that comes into view while the outer one is still beside the robot.
OUTER = {"x": -2.0, "offset": 2.05, "radius": 0.45}
ON_PATH = {"x": 2.4, "offset": 1.05, "radius": 0.55}


def _pair_world(tmp_path):  # noqa: ANN001, ANN202
    from rdlnav.world import load_world
    from tests.conftest import write_world

    pits = ", ".join(
        f"{{x = {p['x']}, y = {4 + p['offset']}, radius = {p['radius']}, depth = 0.6}}"
        for p in (OUTER, ON_PATH)
    )
    return load_world(write_world(tmp_path, f"pits = [{pits}]"))


def _drive_past_pair(world, cfg: ExpertCfg) -> dict[str, float]:  # noqa: ANN001
    sim = Simulation(world)
    seen = {"beside_outer_max_m": 0.0, "at_pit_min_m": 9.0, "falls": 0, "max_left_deg": 0.0}

    def on_step(obs, _c) -> None:  # noqa: ANN001
        p = obs.pose
        if abs(p.x - OUTER["x"]) <= OUTER["radius"]:
            seen["beside_outer_max_m"] = max(seen["beside_outer_max_m"], obs.wall_distance_m)
        if abs(p.x - ON_PATH["x"]) <= 0.1:
            seen["at_pit_min_m"] = min(seen["at_pit_min_m"], obs.wall_distance_m)
        seen["falls"] += obs.failures.falling
        seen["max_left_deg"] = max(seen["max_left_deg"], (p.yaw_deg + 180) % 360 - 180)

    rollout(sim, ExpertController(world, cfg), steps=45, on_step=on_step)
    sim.close()
    return seen


def test_an_outer_pit_beside_the_robot_delays_the_swing(tmp_path) -> None:  # noqa: ANN001
    world = _pair_world(tmp_path)
    cap = OUTER["offset"] - OUTER["radius"] - ExpertCfg().pit_clearance_m  # 1.05 m
    seen = _drive_past_pair(world, ExpertCfg())
    assert seen["falls"] == 0
    assert seen["beside_outer_max_m"] <= cap + 0.1, "it stays in until past the outer pit"
    # Then it swings out and passes the pit on the path with its right side clear of the rim.
    assert seen["at_pit_min_m"] > ON_PATH["offset"] + ON_PATH["radius"] + 0.25
    # The late swing stays within max_swing_deg (plus one command) of the route (heading 0).
    assert seen["max_left_deg"] < ExpertCfg().max_swing_deg + 30 + 5
    # Without the cap the same expert swings out at first sight, into the outer pit.
    uncapped = _drive_past_pair(world, ExpertCfg(outer_guard_ahead_m=-9, outer_guard_behind_m=-9))
    assert uncapped["beside_outer_max_m"] > cap + 0.1 and uncapped["falls"] >= 1
    # Without the swing limit the late swing keeps turning left and spins the robot round.
    assert _drive_past_pair(world, ExpertCfg(max_swing_deg=999))["max_left_deg"] > 120
