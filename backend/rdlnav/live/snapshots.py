"""What the live session publishes: immutable snapshots that other threads read without locks."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["CameraFrame", "RobotPoses", "depth_colormap", "jpeg"]


@dataclass(frozen=True, kw_only=True)
class CameraFrame:
    """The latest camera images for display, JPEG-encoded, with the detected guideline cells."""

    version: int
    rgb_jpeg: bytes
    depth_jpeg: bytes
    guide_cells: list[list[bool]]


@dataclass(frozen=True, kw_only=True)
class RobotPoses:
    """World poses of the robot's bodies (position, wxyz quaternion) and the trail so far."""

    version: int
    world_version: int
    bodies: dict[str, tuple[tuple[float, float, float], tuple[float, float, float, float]]]
    trail: tuple[tuple[float, float, float], ...]


def jpeg(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 85])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def depth_colormap(depth_m: np.ndarray, max_m: float) -> np.ndarray:
    """A BGR colour image of a depth map (near: red, far: blue), for display only."""
    scaled = np.clip(1.0 - np.nan_to_num(depth_m, nan=max_m) / max_m, 0.0, 1.0)
    return cv2.applyColorMap((scaled * 255).astype(np.uint8), cv2.COLORMAP_JET)
