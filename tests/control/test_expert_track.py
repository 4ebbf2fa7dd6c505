"""The expert track: the noiseless expert's commands recomputed from recorded poses alone."""

from __future__ import annotations

from rdlnav.control import COMMANDS, ExpertController, TrackPoint, expert_track, rollout
from rdlnav.sim import Observation, Simulation


def test_the_track_repeats_the_commands_the_expert_gave_while_driving(tiny_world) -> None:  # noqa: ANN001
    sim = Simulation(tiny_world)
    seen: list[tuple[Observation, float]] = []
    rollout(sim, ExpertController(tiny_world), steps=60, on_step=lambda o, c: seen.append((o, c)))
    sim.close()
    points = [
        TrackPoint(
            x=o.pose.x,
            y=o.pose.y,
            yaw_deg=o.pose.yaw_deg,
            route_s=o.route_s,
            wall_distance_m=o.wall_distance_m,
        )
        for o, _ in seen
    ]
    track = expert_track(tiny_world, points)
    assert track == [c for _, c in seen]
    assert set(track) <= set(COMMANDS.values) and len(set(track)) > 1


def test_an_empty_track_has_no_commands(tiny_world) -> None:  # noqa: ANN001
    assert expert_track(tiny_world, []) == []
