"""The takeover gate: when the watching expert takes the wheel from a model, and hands it back."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from rdlnav.control import ExpertController, GatedController, TakeoverGate, rollout
from rdlnav.sim import FailureFlags, Simulation
from tests.conftest import write_world

# The tiny world's first straight: the wall along y = 4 from x = -4 to 4, travel towards +x,
# the robot on the +y side (heading 0 deg; + turns left, away from the wall). One big pit on
# the path at x = 1, 1.05 m out.
PIT = {"x": 1.0, "offset": 1.05, "radius": 0.55}
LEFT, STRAIGHT, RIGHT = 30.0, 0.0, -20.0


@pytest.fixture(scope="module")
def gate(tmp_path_factory: pytest.TempPathFactory) -> TakeoverGate:
    from rdlnav.world import load_world

    pit = f"{{x = {PIT['x']}, y = {4 + PIT['offset']}, radius = {PIT['radius']}, depth = 0.6}}"
    world = load_world(write_world(tmp_path_factory.mktemp("pit"), f"pits = [{pit}]"))
    return TakeoverGate(ExpertController(world))


def at(gate: TakeoverGate, x: float, wall_m: float = 0.95, yaw_deg: float = 0.0) -> SimpleNamespace:
    """An observation on the first straight at `x`, `wall_m` from the wall."""
    s, _ = gate.world.route.project([[x, 4.0]])
    return SimpleNamespace(
        pose=SimpleNamespace(x=x, y=4.0 + wall_m, yaw_deg=yaw_deg),
        wall_distance_m=wall_m,
        route_s=float(s[0]),
        failures=FailureFlags(),
    )


def test_a_model_driving_into_a_pit_is_taken_over_and_one_steering_away_is_not(gate) -> None:  # noqa: ANN001
    near = at(gate, PIT["x"] - PIT["radius"] - 1.5)  # the rim 1.5 m ahead, on the line
    assert gate.trigger(near, STRAIGHT, LEFT) == "pit"
    assert gate.trigger(near, LEFT, LEFT) is None, "it turns away as the expert does"
    far = at(gate, PIT["x"] - PIT["radius"] - 4.0)  # the rim 4 m ahead: not yet
    assert gate.trigger(far, STRAIGHT, STRAIGHT) is None
    swung = at(gate, PIT["x"], wall_m=PIT["offset"] + PIT["radius"] + 0.55)  # beside, clear
    assert gate.trigger(swung, STRAIGHT, STRAIGHT) is None


def test_wall_limits_inside_the_band_and_only_when_the_model_does_not_correct(gate) -> None:  # noqa: ANN001
    fail = gate.world.spec.failures
    near = at(gate, -3.0, wall_m=fail.near_m + 0.05)
    assert gate.trigger(near, RIGHT, LEFT) == "too_near"
    assert gate.trigger(near, LEFT, LEFT) is None
    assert gate.trigger(at(gate, -3.0, wall_m=fail.near_m + 0.2), RIGHT, LEFT) is None
    far = at(gate, -3.0, wall_m=fail.far_m - 0.1)
    assert gate.trigger(far, LEFT, RIGHT) == "too_far"
    assert gate.trigger(far, RIGHT, RIGHT) is None
    # Beside the pit the expert itself swings out to 2.15 m: the limit is far_m there.
    assert gate.far_limit(at(gate, PIT["x"]).route_s) == pytest.approx(fail.far_m)
    assert gate.trigger(at(gate, PIT["x"], wall_m=fail.far_m - 0.1), LEFT, RIGHT) is None


def test_lost_heading(gate) -> None:  # noqa: ANN001
    off = at(gate, -3.0, yaw_deg=100.0)  # turned away from the wall, off the route
    assert gate.trigger(off, LEFT, RIGHT) == "heading"
    assert gate.trigger(off, RIGHT, RIGHT) is None
    assert gate.trigger(at(gate, -3.0, yaw_deg=-100.0), RIGHT, LEFT) == "heading"


def test_hands_back_after_the_hold_once_the_pit_is_behind(gate) -> None:  # noqa: ANN001
    gate.reset()
    assert gate.update(at(gate, PIT["x"] - PIT["radius"] - 1.5), STRAIGHT, LEFT)
    beside = at(gate, PIT["x"], wall_m=PIT["offset"] + PIT["radius"] + 0.55)
    for _ in range(gate.cfg.hold_steps + 3):
        assert gate.update(beside, STRAIGHT, STRAIGHT), "beside the pit: the expert keeps it"
    past = at(gate, PIT["x"] + PIT["radius"] + 2.0)
    assert not gate.update(past, STRAIGHT, STRAIGHT), "the pit is behind: handed back"
    gate.reset()
    assert gate.update(at(gate, -3.0, wall_m=0.75), RIGHT, LEFT)
    held = [gate.update(at(gate, -3.0), STRAIGHT, STRAIGHT) for _ in range(gate.cfg.hold_steps)]
    assert all(held[:-1]) and not held[-1], "resolved at once, but held for hold_steps"


class _WallHugger:
    """A model that keeps turning into the wall."""

    name = "hugger"

    def reset(self) -> None:
        pass

    def act(self, obs: object) -> float:
        return RIGHT


def test_the_expert_is_never_taken_over_and_a_wall_hugger_is(tiny_world) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    expert = GatedController(ExpertController(tiny_world), ExpertController(tiny_world))
    took: list[bool] = []
    rollout(sim, expert, steps=60, on_step=lambda o, c: took.append(expert.expert_driving))
    assert not any(took)
    gated = GatedController(_WallHugger(), ExpertController(tiny_world))
    took.clear()
    r = rollout(sim, gated, steps=60, on_step=lambda o, c: took.append(gated.expert_driving))
    assert 0 < sum(took) < 60 and r.failures.as_dict()["falling"] == 0
    sim.close()
