"""Gymnasium environments of the wall-following task; importing this package registers them.

- `rdlnav/WallFollow-v0`: the three commands {-20, 0, +30} as a Discrete(3) action.
- `rdlnav/WallFollowContinuous-v0`: a heading change in degrees, a Box in [-20, +30].

`gymnasium.make("rdlnav/WallFollow-v0", world="train")` takes the keyword arguments of
`WallFollowEnv` (world name or file, max_steps, terminate_on_failure, reward, render_mode).
"""

from __future__ import annotations

import gymnasium

from rdlnav._lazy import lazy_exports

ENV_IDS = {
    "rdlnav/WallFollow-v0": {"continuous": False},
    "rdlnav/WallFollowContinuous-v0": {"continuous": True},
}
for _id, _kwargs in ENV_IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point="rdlnav.gym.env:WallFollowEnv", kwargs=_kwargs)

_EXPORTS = {
    "WallFollowEnv": "env",
    "RewardCfg": "reward",
    "route_progress_m": "reward",
    "step_reward": "reward",
    "observation_space": "spaces",
    "to_observation": "spaces",
}
__all__ = sorted([*_EXPORTS, "ENV_IDS"])


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
