"""Feature statistics as LeRobot stores them: per episode, and aggregated over the dataset.

Each feature gets min, max, mean, std, count and the quantiles q01, q10, q50, q90, q99. Vectors
are reduced over frames (one value per dimension). Images are reduced over frames and pixels,
one value per channel, shaped (C, 1, 1); as in LeRobot they are computed on a sample of at most
100 frames, downsampled by 2 when the image is 300 px or wider. The aggregate weights each
episode by its count (the mean and variance exactly, the quantiles approximately), which is
how LeRobot aggregates.
"""

from __future__ import annotations

import numpy as np

__all__ = ["QUANTILES", "aggregate", "image_stats", "sample_indices", "vector_stats"]

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
_Q_KEYS = tuple(f"q{round(q * 100):02d}" for q in QUANTILES)
Stats = dict[str, np.ndarray]


def sample_indices(n: int, *, least: int = 100, most: int = 10_000) -> list[int]:
    """The frames whose images the statistics read: evenly spaced, n**0.75 of them or 100."""
    count = max(min(least, n), min(int(n**0.75), most))
    return np.round(np.linspace(0, n - 1, count)).astype(int).tolist()


def downsample(img: np.ndarray, *, target: int = 150, threshold: int = 300) -> np.ndarray:
    """An (H, W, ...) image thinned to about `target` px on its long side, if that is large."""
    h, w = img.shape[:2]
    if max(h, w) < threshold:
        return img
    step = int(max(h, w) / target)
    return img[::step, ::step]


def _summary(values: np.ndarray, count: int) -> Stats:
    """Statistics of (N, D) values along axis 0."""
    as_float = values.astype(np.float64)
    stats: Stats = {
        "min": values.min(axis=0),
        "max": values.max(axis=0),
        "mean": as_float.mean(axis=0),
        "std": as_float.std(axis=0),
        "count": np.array([count], np.int64),
    }
    for key, q in zip(_Q_KEYS, np.quantile(as_float, QUANTILES, axis=0), strict=True):
        stats[key] = q
    return stats


def vector_stats(values: np.ndarray) -> Stats:
    """Statistics of one feature over an episode's frames: (T,) or (T, D) values."""
    return _summary(values.reshape(len(values), -1), len(values))


def image_stats(images: np.ndarray, *, scale: float) -> Stats:
    """Per-channel statistics of (N, H, W, C) images, divided by `scale`, shaped (C, 1, 1)."""
    channels = images.shape[-1]
    stats = _summary(images.reshape(-1, channels) / scale, len(images))
    return {k: v if k == "count" else v.reshape(channels, 1, 1) for k, v in stats.items()}


def _weighted(values: list[np.ndarray], counts: np.ndarray) -> np.ndarray:
    stacked = np.stack(values).astype(np.float64)
    weights = counts.reshape(-1, *([1] * (stacked.ndim - 1)))
    return (stacked * weights).sum(axis=0) / counts.sum()


def aggregate(per_episode: list[dict[str, Stats]]) -> dict[str, Stats]:
    """The dataset's statistics from its episodes' statistics."""
    out: dict[str, Stats] = {}
    for key in per_episode[0]:
        stats = [ep[key] for ep in per_episode]
        counts = np.array([s["count"][0] for s in stats], np.float64)
        mean = _weighted([s["mean"] for s in stats], counts)
        var = _weighted([s["std"] ** 2 + (s["mean"] - mean) ** 2 for s in stats], counts)
        out[key] = {
            "min": np.min(np.stack([s["min"] for s in stats]), axis=0),
            "max": np.max(np.stack([s["max"] for s in stats]), axis=0),
            "mean": mean,
            "std": np.sqrt(var),
            "count": np.array([int(counts.sum())], np.int64),
            **{q: _weighted([s[q] for s in stats], counts) for q in _Q_KEYS},
        }
    return out
