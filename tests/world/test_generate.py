"""Generated worlds: valid, deterministic, of the shipped worlds' kind, and drivable."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rdlnav.cli import main
from rdlnav.world import (
    WorldFileError,
    generate_world,
    load_world,
    load_world_spec,
    resolve_world_path,
    world_problems,
    world_toml,
)
from rdlnav.world.placement import corners_of
from rdlnav.world.route import Route, expand_fillets
from rdlnav.world.spec import WorldSpec

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
EVAL_SEEDS = (101, 102, 103)


def _route(spec: WorldSpec) -> Route:
    return Route(expand_fillets(spec.route.points))


def _located(spec: WorldSpec, key: str) -> list[tuple[float, float, float]]:
    """(s, distance from the wall, radius) of each pit or hole, in order along the route."""
    circles = getattr(spec.terrain, key)
    s, d = _route(spec).project(np.array([(c.x, c.y) for c in circles]))
    return sorted(zip(s.tolist(), d.tolist(), [c.radius for c in circles], strict=True))


def test_the_same_seed_gives_the_same_world_and_another_seed_another() -> None:
    assert generate_world(101) == generate_world(101)
    shapes = {tuple(map(tuple, generate_world(seed).route.points)) for seed in EVAL_SEEDS}
    assert len(shapes) == len(EVAL_SEEDS)


@pytest.mark.parametrize("seed", [*range(12), *EVAL_SEEDS])
def test_a_generated_world_is_valid_and_its_route_in_the_length_band(seed: int) -> None:
    spec = WorldSpec.model_validate(generate_world(seed).model_dump())
    assert 130 <= _route(spec).length <= 200
    assert world_problems(spec) == []


def test_the_failure_thresholds_are_those_of_the_test_world() -> None:
    test = load_world_spec(WORLDS / "test.toml")
    assert all(generate_world(seed).failures == test.failures for seed in EVAL_SEEDS)


@pytest.mark.parametrize("seed", EVAL_SEEDS)
def test_the_route_has_a_bay_a_protrusion_and_both_kinds_of_corner(seed: int) -> None:
    spec = generate_world(seed)
    turns = "".join(
        "R" if c.turn_deg < -60 else "L" if c.turn_deg > 60 else "."
        for c in corners_of(_route(spec), spec.route.points)
    )
    loop = turns + turns[:3]
    assert "RLLR" in loop, turns  # a bay: in round a convex corner, two concave, out again
    assert "LRRL" in loop, turns  # a protrusion: the other way round
    radii = [p[2] if len(p) > 2 else 0 for p in spec.route.points]
    assert 0 in radii and any(r > 0 for r in radii)


@pytest.mark.parametrize("seed", EVAL_SEEDS)
def test_pits_lie_on_the_path_past_corners_and_in_outer_then_path_pairs(seed: int) -> None:
    spec = generate_world(seed)
    pits = _located(spec, "pits")
    on_path = [p for p in pits if 1.0 <= p[1] <= 1.2]
    outer = [p for p in pits if 1.9 <= p[1] <= 2.2]
    assert len(pits) == 13 and len(on_path) >= 8 and len(outer) == 3
    for s, _, _ in outer:
        assert any(math.isclose(t - s, 4.4, abs_tol=0.1) for t, d, _ in on_path), s
    corners = [c for c in corners_of(_route(spec), spec.route.points) if c.sharp_convex]
    past = [p for p in on_path if any(2.7 <= p[0] - c.s <= 3.3 for c in corners)]
    assert past, "no pit just past a sharp convex corner"


@pytest.mark.parametrize("seed", EVAL_SEEDS)
def test_holes_of_both_sizes_lie_near_the_path_and_hills_gentle_and_steep(seed: int) -> None:
    spec = generate_world(seed)
    holes = _located(spec, "holes")
    assert len(holes) >= 15 and all(0.69 <= d <= 1.29 for _, d, _ in holes)
    assert {r for *_, r in holes} >= {0.13, 0.26}
    hills = spec.terrain.hills
    assert sum(h.radius >= 4 and 0 < h.height <= 0.5 for h in hills) >= 4
    assert sum(h.radius < 2 and h.height >= 1.3 for h in hills) >= 3


@pytest.mark.parametrize("seed", EVAL_SEEDS)
def test_start_poses_are_spread_along_the_route(seed: int) -> None:
    spec = generate_world(seed)
    length = _route(spec).length
    s = sorted(start.s for start in spec.starts)
    gaps = np.diff([*s, s[0] + length])
    assert len(s) == 7 and gaps.max() < length / 3


def test_the_world_file_written_loads_back_to_the_same_world(tmp_path: Path) -> None:
    spec = generate_world(102)
    text = world_toml(spec)
    assert text.count("m from the wall") == len(spec.terrain.pits) + len(spec.terrain.holes) + len(
        spec.terrain.hills
    )
    path = tmp_path / "gen.toml"
    path.write_text(text)
    assert load_world_spec(path) == spec
    shipped = load_world_spec(WORLDS / "test.toml")
    path.write_text(world_toml(shipped))
    assert load_world_spec(path) == shipped


def test_gen_names_resolve_to_the_generated_world_and_bad_ones_are_refused() -> None:
    assert load_world_spec(resolve_world_path("gen:103", WORLDS)) == generate_world(103)
    for bad in ("gen:abc", "gen:-1", "gen:", "gen:99999999999"):
        with pytest.raises(WorldFileError, match="gen:N"):
            resolve_world_path(bad, WORLDS)
    with pytest.raises(ValueError, match="seed"):
        generate_world(-1)


def test_world_generate_writes_the_file_and_world_check_reads_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.toml"
    assert main(["world", "generate", "--seed", "101", "--out", str(out)]) == 0
    assert load_world_spec(out) == generate_world(101)
    assert main(["world", "generate", "--seed", "101"]) == 0
    assert capsys.readouterr().out.endswith(out.read_text())
    assert main(["world", "check", str(out)]) == 0
    with pytest.raises(SystemExit) as exit_:
        main(["world", "generate", "--seed", "abc"])
    assert exit_.value.code == 2 and "world seed" in capsys.readouterr().err


def test_world_check_names_a_start_pose_in_a_pit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = generate_world(101)
    x, y, _ = _route(spec).pose_at(spec.starts[0].s, spec.route.desired_offset_m)
    doc = spec.model_dump()
    doc["terrain"]["pits"].append({"x": round(x, 2), "y": round(y, 2), "radius": 0.6, "depth": 0.6})
    bad = WorldSpec.model_validate(doc)
    path = tmp_path / "bad.toml"
    path.write_text(world_toml(bad))
    assert main(["world", "check", str(path)]) == 1
    assert "starts[0]" in capsys.readouterr().out


def test_the_expert_drives_past_two_pairs_of_pits_without_falling() -> None:
    from rdlnav.control import rollout
    from rdlnav.control.expert import ExpertController
    from rdlnav.sim import Simulation

    world = load_world("gen:101")
    pits = [(p.x, p.y) for p in world.spec.terrain.pits]
    sim = Simulation(world)
    try:
        result = rollout(sim, ExpertController(world), steps=150, start=0)
    finally:
        sim.close()
    assert result.failures.as_dict()["falling"] == 0
    passed = {i for x, y in result.path for i, p in enumerate(pits) if math.dist((x, y), p) < 2.5}
    assert len(passed) >= 4  # start 0 of gen:101 lies 5 m before two outer-then-path pairs
