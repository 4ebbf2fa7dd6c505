"""The Gymnasium environment: the API checker, the same drive as `rdlnav run`, seeded resets."""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Iterator
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
from gymnasium.utils.env_checker import check_env

import rdlnav.gym
from rdlnav.cli import main
from rdlnav.control import COMMANDS, RandomWalkController
from rdlnav.gym import WallFollowEnv
from rdlnav.gym.reward import RewardCfg
from rdlnav.sim import FAILURE_KEYS

WALL_FOLLOW = "rdlnav/WallFollow-v0"
CONTINUOUS = "rdlnav/WallFollowContinuous-v0"
# gymnasium advises a Box action in [-1, 1]; ours is the command range in degrees on purpose.
_NOT_NORMALISED = "we recommend using a symmetric and normalized space"


@pytest.fixture
def make_env(tiny_world_path: Path) -> Iterator:
    made: list[gymnasium.Env] = []

    def make(env_id: str = WALL_FOLLOW, **kwargs: object) -> WallFollowEnv:
        env = gymnasium.make(env_id, world=str(tiny_world_path), **kwargs)
        made.append(env)
        return env.unwrapped

    yield make
    for env in made:
        env.close()


def _rdlnav_run(world: Path, capsys: pytest.CaptureFixture, *args: str) -> dict:
    assert main(["run", "--world", str(world), "--json", *args]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.mark.parametrize("env_id", [WALL_FOLLOW, CONTINUOUS])
def test_check_env_passes_without_warnings(make_env, env_id: str) -> None:
    env = make_env(env_id, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    left = [str(w.message) for w in caught if _NOT_NORMALISED not in str(w.message)]
    assert not left


def test_registered_ids_and_spaces(make_env) -> None:
    assert set(rdlnav.gym.ENV_IDS) <= set(gymnasium.registry)
    env = make_env()
    assert env.action_space == gymnasium.spaces.Discrete(3)
    space = env.observation_space
    assert space["rgb"].shape == (240, 320, 3) and space["rgb"].dtype == np.uint8
    assert space["depth"].shape == (240, 320) and space["depth"].dtype == np.float32
    assert space["depth_grid"].shape == (96,) and space["expert"].shape == (4,)
    cont = make_env(CONTINUOUS)
    assert (cont.action_space.low[0], cont.action_space.high[0]) == (-20.0, 30.0)


def test_expert_from_info_drives_like_rdlnav_run(
    make_env, tiny_world_path: Path, capsys: pytest.CaptureFixture
) -> None:
    env = make_env()
    _, info = env.reset(options={"start": 1})
    for _ in range(100):
        _, _, _, _, info = env.step(info["expert_action"])
    run = _rdlnav_run(tiny_world_path, capsys, "--steps", "100", "--start", "1")
    assert sum(run["failures"].values()) > 0, "a drive without failures compares nothing"
    assert info["failure_totals"] == run["failures"]
    assert round(info["distance_m"], 3) == run["distance_m"]


@pytest.mark.parametrize("env_id", [WALL_FOLLOW, CONTINUOUS])
def test_random_walk_drives_like_rdlnav_run(
    make_env, tiny_world_path: Path, capsys: pytest.CaptureFixture, env_id: str
) -> None:
    env = make_env(env_id)
    walk = RandomWalkController(seed=3)
    env.reset(options={"start": 1})
    recovered = 0
    for _ in range(100):
        _, _, _, _, info = env.step(env.action_of(walk.act(env.sim_observation)))
        recovered += info["recovered"]
    run = _rdlnav_run(
        tiny_world_path, capsys, "--steps", "100", "--start", "1", "--driver", "random",
        "--seed", "3",
    )
    assert recovered > 0, "the walk should meet the supervisor at least once"
    assert info["failure_totals"] == run["failures"]
    assert round(info["distance_m"], 3) == run["distance_m"]


def test_seeded_reset_is_deterministic_and_draws_every_start(make_env) -> None:
    env = make_env()
    a, info_a = env.reset(seed=7)
    b, info_b = env.reset(seed=7)
    assert info_a["start"] == info_b["start"]
    assert all(np.array_equal(a[k], b[k]) for k in a)
    starts = {env.reset(seed=s)[1]["start"] for s in range(16)}
    assert starts == {0, 1}


def test_start_option_picks_the_start_pose(make_env, tiny_world) -> None:
    env = make_env()
    _, info = env.reset(seed=0, options={"start": 1})
    x, y, _ = tiny_world.start_pose(1)
    pose = env.sim_observation.pose
    assert info["start"] == 1 and math.hypot(pose.x - x, pose.y - y) < 0.05


@pytest.mark.parametrize(
    ("options", "match"),
    [({"start": 2}, "has 2 start pose"), ({"start": "0"}, "must be an integer"),
     ({"bogus": 1}, "unknown reset option")],
)
def test_bad_reset_options_are_refused(make_env, options: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_env().reset(options=options)


def test_bad_actions_are_refused_and_continuous_ones_clipped(make_env) -> None:
    env = make_env()
    with pytest.raises(ResetNeeded):
        env.step(1)
    env.reset(seed=0)
    for bad in (3, -1, 1.5, True):
        with pytest.raises(ValueError, match="action must be"):
            env.step(bad)
    cont = make_env(CONTINUOUS)
    cont.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        cont.step(np.array([np.nan], dtype=np.float32))
    assert cont.step(np.array([100.0], dtype=np.float32))[4]["command"] == max(COMMANDS.values)
    assert cont.step(np.array([7.5], dtype=np.float32))[4]["command"] == 7.5


def _first_failure(env: WallFollowEnv, steps: int = 100) -> tuple[int, dict]:
    """Drive the seeded random walk from start 1 until an observation needs the supervisor."""
    walk = RandomWalkController(seed=3)
    env.reset(options={"start": 1})
    for k in range(steps):
        _, reward, terminated, _, info = env.step(env.action_of(walk.act(env.sim_observation)))
        if info["failures"]["falling"] or info["failures"]["lost_trajectory"]:
            return k, info | {"terminated": terminated}
    pytest.fail("the random walk never needed the supervisor")


def test_supervisor_resets_by_default_and_terminate_option_ends_there(make_env) -> None:
    env = make_env()
    k, info = _first_failure(env)
    assert not info["terminated"]
    _, reward, terminated, _, after = env.step(1)
    assert after["recovered"] and not terminated
    assert reward == pytest.approx(-RewardCfg().penalty(env.sim_observation))
    k_term, info_term = _first_failure(make_env(terminate_on_failure=True))
    assert k_term == k and info_term["terminated"]


def test_reward_is_progress_along_the_route(make_env) -> None:
    env = make_env(reward=RewardCfg(no_visible_trajectory=0.0))
    _, info = env.reset(options={"start": 0})
    s0, total = info["route_s"], 0.0
    for _ in range(10):
        _, reward, _, _, info = env.step(info["expert_action"])
        total += reward
    assert sum(info["failures"].values()) == 0
    assert total == pytest.approx(info["route_s"] - s0, abs=1e-9)
    assert 0.5 * info["distance_m"] < total <= info["distance_m"] + 1e-9


def test_truncates_after_max_steps(make_env) -> None:
    env = make_env(max_steps=3)
    env.reset(seed=0)
    assert [env.step(1)[3] for _ in range(3)] == [False, False, True]
    with pytest.raises(ValueError, match="max_steps"):
        make_env(max_steps=0)


def test_render_is_the_camera_image_and_close_frees_it(make_env) -> None:
    env = make_env(render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and np.array_equal(frame, obs["rgb"])
    assert set(info["failures"]) == set(FAILURE_KEYS)
    env.close()
    env.close()
    assert env.sim.camera._ctx is None
    with pytest.raises(ClosedEnvironmentError):
        env.reset(seed=0)
    assert make_env().render() is None


@pytest.mark.slow
def test_train_world_by_name() -> None:
    env = gymnasium.make(WALL_FOLLOW, world="train", max_steps=5)
    try:
        obs, info = env.reset(seed=1)
        assert obs in env.observation_space
        assert 0 <= info["start"] < len(env.unwrapped.world.spec.starts)
        for _ in range(5):
            obs, _, terminated, truncated, info = env.step(info["expert_action"])
            assert obs in env.observation_space
        assert truncated and not terminated
    finally:
        env.close()
