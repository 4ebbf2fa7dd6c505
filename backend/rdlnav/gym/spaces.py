"""The environment's observation space and the observations in it, from the sim's Observation.

Every value comes from the simulation's own camera and perception path (`rdlnav.perception`),
the one the recorder stores and the learned controllers drive from:
- "rgb": the colour image, uint8, 240x320x3.
- "depth": metric depth along the optical axis, float32 metres, 240x320; pixels with no return
  read the camera's far plane (the space's upper bound).
- "depth_grid": the 96-value depth grid (block mean and variance of normalised depth).
- "expert": the 4 expert features (guideline position in the lowest and middle grid rows,
  previous command and sum of the last commands, scaled).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from rdlnav.control import COMMANDS
from rdlnav.perception import PerceptionCfg
from rdlnav.sim import Observation, Simulation

__all__ = ["far_plane_m", "observation_space", "to_observation"]


def _expert_bounds(cfg: PerceptionCfg) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest value of each expert feature under this perception config."""
    scale = cfg.command_scale_deg
    lo_cmd, hi_cmd = min(COMMANDS.values) / scale, max(COMMANDS.values) / scale
    low = np.array([0.0, 0.0, lo_cmd, lo_cmd], dtype=np.float32)
    high = np.array([1.0, 1.0, hi_cmd, hi_cmd], dtype=np.float32)
    high[:2] = max(1.0, cfg.not_visible_value)
    low[:2] = min(0.0, cfg.not_visible_value)
    return low, high


def far_plane_m(sim: Simulation) -> float:
    """The camera's far plane in metres: the depth of a pixel that sees nothing."""
    return float(sim.model.vis.map.zfar * sim.model.stat.extent)


def observation_space(sim: Simulation) -> spaces.Dict:
    """The Dict space of this simulation's camera and perception."""
    cam = sim.camera.intrinsics
    h, w = cam.height, cam.width
    cfg = sim.perception.cfg
    low, high = _expert_bounds(cfg)
    return spaces.Dict(
        {
            "rgb": spaces.Box(0, 255, (h, w, 3), np.uint8),
            "depth": spaces.Box(0.0, far_plane_m(sim), (h, w), np.float32),
            "depth_grid": spaces.Box(0.0, 1.0, (cfg.n_depth,), np.float32),
            "expert": spaces.Box(low, high, dtype=np.float32),
        }
    )


def to_observation(obs: Observation, far_m: float) -> dict[str, np.ndarray]:
    """The space's observation of a sim Observation; new arrays, never the sim's own."""
    return {
        "rgb": obs.rgb.copy(),
        "depth": np.clip(obs.depth, 0.0, far_m).astype(np.float32, copy=False),
        "depth_grid": obs.features.depth_grid.astype(np.float32, copy=True),
        "expert": obs.features.expert.astype(np.float32, copy=True),
    }
