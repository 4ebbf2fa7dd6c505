"""Terrain heights: seeded roughness, hills, small holes and big pits on a regular grid."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from rdlnav.world.route import Route
from rdlnav.world.spec import Circle, TerrainSpec

__all__ = ["Terrain", "generate_terrain"]


@dataclass(frozen=True, kw_only=True)
class Terrain:
    """Heights on a grid: row j is y = y0 + j*res, column i is x = x0 + i*res.

    `nominal` is the same ground without holes and pits: the fall detector compares the robot's
    height with it, so that "in a pit" means below where the ground would have been.
    """

    heights: np.ndarray
    nominal: np.ndarray
    x0: float
    y0: float
    resolution: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights.shape  # type: ignore[return-value]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the grid."""
        ny, nx = self.heights.shape
        return (
            self.x0,
            self.x0 + (nx - 1) * self.resolution,
            self.y0,
            self.y0 + (ny - 1) * self.resolution,
        )

    def height_at(self, x: float, y: float, *, nominal: bool = False) -> float:
        """Bilinear height at (x, y), clamped to the grid."""
        grid = self.nominal if nominal else self.heights
        ny, nx = grid.shape
        fx = min(max((x - self.x0) / self.resolution, 0.0), nx - 1.000001)
        fy = min(max((y - self.y0) / self.resolution, 0.0), ny - 1.000001)
        i, j = int(fx), int(fy)
        tx, ty = fx - i, fy - j
        top = grid[j, i] * (1 - tx) + grid[j, i + 1] * tx
        bottom = grid[j + 1, i] * (1 - tx) + grid[j + 1, i + 1] * tx
        return float(top * (1 - ty) + bottom * ty)


def _grid(spec: TerrainSpec) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Grid coordinates; the grid is rounded up to whole tiles of spec.tile_m."""
    cells_per_tile = max(1, round(spec.tile_m / spec.resolution))
    tiles_x = int(np.ceil(spec.size[0] / (cells_per_tile * spec.resolution)))
    tiles_y = int(np.ceil(spec.size[1] / (cells_per_tile * spec.resolution)))
    nx, ny = tiles_x * cells_per_tile + 1, tiles_y * cells_per_tile + 1
    x0 = spec.center[0] - (nx - 1) * spec.resolution / 2
    y0 = spec.center[1] - (ny - 1) * spec.resolution / 2
    return x0 + np.arange(nx) * spec.resolution, y0 + np.arange(ny) * spec.resolution, nx, ny


def _roughness(spec: TerrainSpec, shape: tuple[int, int]) -> np.ndarray:
    if spec.roughness_amplitude == 0:
        return np.zeros(shape)
    rng = np.random.default_rng(spec.seed)
    noise = rng.standard_normal(shape).astype(np.float32)
    sigma = spec.roughness_scale / spec.resolution
    fine = cv2.GaussianBlur(noise, (0, 0), sigmaX=sigma, borderType=cv2.BORDER_REFLECT)
    coarse = cv2.GaussianBlur(
        noise[::-1].copy(), (0, 0), sigmaX=sigma * 4, borderType=cv2.BORDER_REFLECT
    )
    field = fine / (fine.std() + 1e-9) + 0.7 * coarse / (coarse.std() + 1e-9)
    return spec.roughness_amplitude * field.astype(np.float64) / np.abs(field).max()


def _depressions(xx: np.ndarray, yy: np.ndarray, circles: list[Circle]) -> np.ndarray:
    """Steep-walled round depressions: full depth inside 0.8 r, a cosine rim out to r."""
    out = np.zeros_like(xx)
    for c in circles:
        r = np.hypot(xx - c.x, yy - c.y) / c.radius
        profile = np.where(
            r < 0.8, 1.0, np.where(r < 1.0, 0.5 + 0.5 * np.cos((r - 0.8) / 0.2 * np.pi), 0.0)
        )
        out = np.minimum(out, -c.depth * profile)
    return out


def _wall_distance(
    route: Route, x0: float, y0: float, res: float, shape: tuple[int, int]
) -> np.ndarray:
    """Unsigned distance from each grid point to the wall line, to within about one cell.

    A distance transform of the rasterised route: milliseconds, where exact point-to-polyline
    distances for a quarter of a million grid points take seconds.
    """
    shift = 4
    pixels = np.round((route.vertices - (x0, y0)) / res * (1 << shift)).astype(np.int32)
    canvas = np.full(shape, 255, dtype=np.uint8)
    cv2.polylines(
        canvas,
        [pixels.reshape(-1, 1, 2)],
        isClosed=True,
        color=0,
        thickness=1,
        lineType=cv2.LINE_8,
        shift=shift,
    )
    return cv2.distanceTransform(canvas, cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * res


def generate_terrain(spec: TerrainSpec, route: Route) -> Terrain:
    """Build the heightfield of a world: deterministic for a given spec."""
    xs, ys, nx, ny = _grid(spec)
    xx, yy = np.meshgrid(xs, ys)
    rough = _roughness(spec, (ny, nx))
    if spec.smooth_band_m > 0:
        # The guideline is paint on the ground: keep the ground by the wall smooth so that it
        # lies flat, while the roughness returns a little farther out.
        dist = _wall_distance(route, float(xs[0]), float(ys[0]), spec.resolution, (ny, nx))
        fade = np.clip(dist / spec.smooth_band_m, 0.0, 1.0)
        rough *= fade * fade * (3 - 2 * fade)
    hills = np.zeros_like(xx)
    for h in spec.hills:
        sigma = h.radius / 2
        hills += h.height * np.exp(-((xx - h.x) ** 2 + (yy - h.y) ** 2) / (2 * sigma**2))
    nominal = rough + hills
    heights = nominal + _depressions(xx, yy, [*spec.holes, *spec.pits])
    return Terrain(
        heights=heights,
        nominal=nominal,
        x0=float(xs[0]),
        y0=float(ys[0]),
        resolution=spec.resolution,
    )
