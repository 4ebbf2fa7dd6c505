"""Drive a controller through the Gymnasium environment and print its failure totals.

    python examples/gym_expert.py --world train --steps 300
    python examples/gym_expert.py --driver model:ID --steps 300

The driver is any headless driver name `rdlnav run` takes (expert, random, model:ID|PATH). The
continuous environment is used, so each controller's command is applied as it is (to float32
precision): the same drive as `rdlnav run` with the same world, driver, seed and start.
"""

from __future__ import annotations

import argparse

import gymnasium

import rdlnav.gym  # noqa: F401  (registers the environments)
from rdlnav.learning.drivers import make_controller
from rdlnav.settings import get_settings


def main(argv: list[str] | None = None) -> None:
    """Parse the arguments, drive `--steps` control steps, print what happened."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--world", default="train", help="a world name in worlds/ or a world file")
    p.add_argument("--driver", default="expert", help="expert, random or model:ID|PATH")
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--start", type=int, default=0)
    args = p.parse_args(argv)
    env = gymnasium.make("rdlnav/WallFollowContinuous-v0", world=args.world, max_steps=args.steps)
    sim_env = env.unwrapped
    controller = make_controller(
        args.driver, sim_env.world, models_dir=get_settings().models_dir, seed=args.seed
    )
    controller.reset()
    _, info = env.reset(seed=args.seed, options={"start": args.start})
    total_reward, truncated = 0.0, False
    while not truncated:
        command = controller.act(sim_env.sim_observation)
        _, reward, _, truncated, info = env.step(sim_env.action_of(command))
        total_reward += float(reward)
    env.close()
    print(f"{info['step']} steps, {info['distance_m']:.1f} m, reward {total_reward:.1f}")
    for key, n in info["failure_totals"].items():
        print(f"  {key:<22} {n:>5}")


if __name__ == "__main__":
    main()
