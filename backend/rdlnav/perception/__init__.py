"""Perception: depth grid, guideline detection and expert features."""

from rdlnav.perception.features import (
    FEATURE_NAMES,
    Features,
    Perception,
    PerceptionCfg,
    SteeringHistory,
    depth_grid,
    guideline_cells,
    guideline_mask,
    guideline_position,
)

__all__ = [
    "FEATURE_NAMES",
    "Features",
    "Perception",
    "PerceptionCfg",
    "SteeringHistory",
    "depth_grid",
    "guideline_cells",
    "guideline_mask",
    "guideline_position",
]
