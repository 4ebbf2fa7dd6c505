"""Perception: the paper's depth grid and expert features, one code path for every caller.

Recording, training and driving all call `Perception.compute`, so features computed when a frame
is recorded and when a model drives are identical for the same images and command history.

Feature layout (100 values, see FEATURE_NAMES):
- depth grid, 96 values: the 320x240 depth image in 40x40 blocks, 6 rows x 8 columns, row by
  row, left to right; each block gives (mean, variance) of its normalised depth. Depth is
  normalised to the sensor range: d' = (d - depth_min_m) / (depth_max_m - depth_min_m), clipped
  to [0, 1]; readings beyond the range, and pixels with no return, count as 1 (far).
- expert features, 4 values: the guideline's position in the lowest and in the middle grid row
  (0 = left edge of the image, 1 = right edge; `not_visible_value` when absent from that row),
  the previous command / command_scale_deg, and the sum of the last five commands /
  (5 * command_scale_deg).
"""

from __future__ import annotations

import hashlib
import json
from collections import deque
from dataclasses import asdict, dataclass, field

import cv2
import numpy as np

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


@dataclass(frozen=True, kw_only=True)
class PerceptionCfg:
    """The paper's grid and feature definitions (section 4), with the sensor range we chose."""

    block_px: int = 40
    rows: int = 6
    cols: int = 8
    depth_min_m: float = 0.4
    depth_max_m: float = 6.0
    middle_row: int = 3
    # HSV thresholds (OpenCV scale: H 0-180, S and V 0-255) for the yellow guideline.
    guide_hue: tuple[int, int] = (18, 36)
    guide_min_sat: int = 120
    guide_min_val: int = 70
    guide_min_cell_fraction: float = 0.01
    not_visible_value: float = 1.25
    history_len: int = 5
    command_scale_deg: float = 30.0

    @property
    def n_depth(self) -> int:
        return 2 * self.rows * self.cols

    def layout_hash(self) -> str:
        """A short hash of everything that defines the feature vector; models record it."""
        blob = json.dumps({"names": feature_names(self), **asdict(self)}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def feature_names(cfg: PerceptionCfg) -> list[str]:
    """Names of the feature vector's entries, in order."""
    names = [
        f"depth_{stat}_r{r}c{c}"
        for r in range(cfg.rows)
        for c in range(cfg.cols)
        for stat in ("mean", "var")
    ]
    return names + ["guide_low", "guide_mid", "prev_command", "sum_last_commands"]


FEATURE_NAMES = tuple(feature_names(PerceptionCfg()))


@dataclass(frozen=True, kw_only=True)
class Features:
    """What perception extracts from one frame."""

    depth_grid: np.ndarray  # (96,) float32
    expert: np.ndarray  # (4,) float32
    guide_cells: np.ndarray  # (rows, cols) bool: cells where the guideline was detected
    guideline_visible: bool

    @property
    def vector(self) -> np.ndarray:
        """The 100-value feature vector in FEATURE_NAMES order."""
        return np.concatenate([self.depth_grid, self.expert])


def depth_grid(depth_m: np.ndarray, cfg: PerceptionCfg) -> np.ndarray:
    """Block mean and variance of normalised depth, interleaved, row by row."""
    h, w = cfg.rows * cfg.block_px, cfg.cols * cfg.block_px
    if depth_m.shape != (h, w):
        raise ValueError(f"depth image must be {h}x{w}, got {depth_m.shape[0]}x{depth_m.shape[1]}")
    span = cfg.depth_max_m - cfg.depth_min_m
    d = np.where(np.isfinite(depth_m) & (depth_m > 0), depth_m, cfg.depth_max_m)
    norm = np.clip((d - cfg.depth_min_m) * np.float32(1 / span), 0.0, 1.0, dtype=np.float32)
    # One row per block (row by row, left to right); E[x^2] - E[x]^2 in float32 is exact to
    # ~1e-7 here and about seven times faster than np.var on this hot path.
    blocks = norm.reshape(cfg.rows, cfg.block_px, cfg.cols, cfg.block_px).transpose(0, 2, 1, 3)
    blocks = blocks.reshape(cfg.rows * cfg.cols, cfg.block_px * cfg.block_px)
    mean = blocks.mean(axis=1)
    var = np.maximum(np.einsum("ij,ij->i", blocks, blocks) / blocks.shape[1] - mean * mean, 0.0)
    return np.stack([mean, var], axis=-1).reshape(-1).astype(np.float32)


def guideline_mask(rgb: np.ndarray, cfg: PerceptionCfg) -> np.ndarray:
    """Pixels whose colour is the guideline's (a bool image)."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    lo = np.array([cfg.guide_hue[0], cfg.guide_min_sat, cfg.guide_min_val], dtype=np.uint8)
    hi = np.array([cfg.guide_hue[1], 255, 255], dtype=np.uint8)
    return cv2.inRange(hsv, lo, hi) > 0


def guideline_cells(mask: np.ndarray, cfg: PerceptionCfg) -> np.ndarray:
    """Fraction of guideline pixels in each grid cell, shape (rows, cols)."""
    blocks = mask.reshape(cfg.rows, cfg.block_px, cfg.cols, cfg.block_px)
    return blocks.mean(axis=(1, 3))


def guideline_position(row_fractions: np.ndarray, cfg: PerceptionCfg) -> float:
    """Centroid of the guideline over one grid row, in [0, 1]; not_visible_value if absent."""
    weights = np.where(row_fractions >= cfg.guide_min_cell_fraction, row_fractions, 0.0)
    total = float(weights.sum())
    if total == 0.0:
        return cfg.not_visible_value
    centres = (np.arange(cfg.cols) + 0.5) / cfg.cols
    return float((weights * centres).sum() / total)


@dataclass(kw_only=True)
class SteeringHistory:
    """The previous command and a FIFO queue of the last few commands."""

    maxlen: int = 5
    _queue: deque[float] = field(default_factory=deque)

    def push(self, command: float) -> None:
        self._queue.append(float(command))
        while len(self._queue) > self.maxlen:
            self._queue.popleft()

    def clear(self) -> None:
        self._queue.clear()

    @property
    def previous(self) -> float:
        return self._queue[-1] if self._queue else 0.0

    @property
    def total(self) -> float:
        return float(sum(self._queue))


class Perception:
    """Features of a frame given the commands applied so far (the history is its state)."""

    def __init__(self, cfg: PerceptionCfg | None = None) -> None:
        self.cfg = cfg or PerceptionCfg()
        self.history = SteeringHistory(maxlen=self.cfg.history_len)

    def reset(self) -> None:
        """Forget the steering history (a new episode, or the supervisor moved the robot)."""
        self.history.clear()

    def record_command(self, command: float) -> None:
        """Tell perception which command was applied in the step that just ran."""
        self.history.push(command)

    def compute(self, rgb: np.ndarray, depth_m: np.ndarray) -> Features:
        """Depth grid and expert features of one RGB-D frame."""
        cfg = self.cfg
        cells = guideline_cells(guideline_mask(rgb, cfg), cfg)
        detected = cells >= cfg.guide_min_cell_fraction
        scale = cfg.command_scale_deg
        expert = np.array(
            [
                guideline_position(cells[cfg.rows - 1], cfg),
                guideline_position(cells[cfg.middle_row], cfg),
                self.history.previous / scale,
                self.history.total / (cfg.history_len * scale),
            ],
            dtype=np.float32,
        )
        return Features(
            depth_grid=depth_grid(depth_m, cfg),
            expert=expert,
            guide_cells=detected,
            guideline_visible=bool(detected.any()),
        )
