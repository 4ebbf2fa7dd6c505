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
