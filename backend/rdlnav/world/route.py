"""Route geometry: the wall as a closed polyline, arc length, and signed distance to it.

The route is listed in the direction of travel and the robot drives on its left, so the wall is
on the robot's right. Signed distance is positive on the robot's side and negative behind the
wall; it is what the failure counters, the expert and the terrain builder all use.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["Route", "RouteError", "check_vertices", "expand_fillets", "offset_curve"]

_ARC_STEP_M = 0.5
_CHUNK = 8_192
_STRAIGHT = 1e-9  # |sin| of a turn below which two segments lie on one line


class RouteError(ValueError):
    """Vertices that no wall can follow; `index` is the offending vertex, where there is one."""

    def __init__(self, message: str, *, index: int | None = None) -> None:
        super().__init__(message)
        self.index = index


def check_vertices(points: Sequence[Sequence[float]]) -> None:
    """Refuse a closed polyline (first vertex repeated at the end) that repeats a vertex, lies
    on one line or turns straight back on itself: the wall and its paint have no side there."""
    v = np.array([p[:2] for p in points[:-1]], dtype=np.float64)
    d = np.roll(v, -1, axis=0) - v  # segment i runs from vertex i to vertex i + 1
    length = np.hypot(d[:, 0], d[:, 1])
    repeats = np.flatnonzero(length == 0)
    if len(repeats):
        i = int(repeats[0])
        raise RouteError(f"({v[i, 0]:g}, {v[i, 1]:g}) is also the vertex after it", index=i)
    before, after = np.roll(d, 1, axis=0), d  # the two segments meeting at each vertex
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    dot = np.einsum("ij,ij->i", before, after)
    straight = np.abs(cross) <= _STRAIGHT * np.roll(length, 1) * length
    if straight.all():
        raise RouteError("all the vertices lie on one line; a route must enclose an area")
    back = np.flatnonzero(straight & (dot < 0))
    if len(back):
        raise RouteError("the route turns straight back on itself here", index=int(back[0]))


def expand_fillets(points: Sequence[Sequence[float]]) -> np.ndarray:
    """Turn vertices [x, y] or [x, y, r] of a closed polyline into a dense open vertex list.

    A vertex with r > 0 becomes an arc of radius r tangent to both of its segments. The first
    vertex is repeated at the end of the input and dropped from the output.
    """
    pts = [tuple(float(v) for v in p) for p in points[:-1]]
    n = len(pts)
    out: list[tuple[float, float]] = []
    for i, p in enumerate(pts):
        r = p[2] if len(p) > 2 else 0.0
        prev, nxt = np.array(pts[i - 1][:2]), np.array(pts[(i + 1) % n][:2])
        here = np.array(p[:2])
        if r <= 0:
            out.append((here[0], here[1]))
            continue
        out.extend(_fillet(prev, here, nxt, r, index=i))
    return np.array(out, dtype=np.float64)


def _fillet(
    prev: np.ndarray, here: np.ndarray, nxt: np.ndarray, r: float, *, index: int
) -> list[tuple[float, float]]:
    a, b = here - prev, nxt - here
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    if la == 0 or lb == 0:
        raise RouteError("repeated vertex", index=index)
    a, b = a / la, b / lb
    turn = math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b))
    if abs(turn) < 1e-6:
        return [(here[0], here[1])]
    t = r * math.tan(abs(turn) / 2)
    if t > min(la, lb) / 2 + 1e-9:
        raise RouteError(
            f"corner radius {r} m needs {t:.2f} m of straight on each side, but the "
            f"neighbouring segments are {la:.2f} m and {lb:.2f} m long",
            index=index,
        )
    side = 1.0 if turn > 0 else -1.0
    normal = side * np.array([-a[1], a[0]])
    centre = here - a * t + normal * r
    start = math.atan2(*(here - a * t - centre)[::-1])
    steps = max(2, math.ceil(abs(turn) * r / _ARC_STEP_M))
    angles = start + np.linspace(0.0, turn, steps + 1)
    return [(centre[0] + r * math.cos(q), centre[1] + r * math.sin(q)) for q in angles]


class Route:
    """A closed polyline with arc-length parametrisation and signed distance queries."""

    def __init__(self, vertices: np.ndarray) -> None:
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise RouteError("a route needs at least 3 vertices of (x, y)")
        self.vertices = v
        self._a = v
        self._d = np.roll(v, -1, axis=0) - v
        self.seg_len = np.hypot(self._d[:, 0], self._d[:, 1])
        if np.any(self.seg_len <= 0):
            raise RouteError("a route has repeated consecutive vertices")
        self.cum_s = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.cum_s[-1])
        area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        self._left_is_inside = area > 0

    def project(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arc length of the nearest route point and signed distance (+ on the robot's side)."""
        pts = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        s_out = np.empty(len(pts))
        d_out = np.empty(len(pts))
        for lo in range(0, len(pts), _CHUNK):
            chunk = pts[lo : lo + _CHUNK]
            s_out[lo : lo + len(chunk)], d_out[lo : lo + len(chunk)] = self._project(chunk)
        sign = np.where(self._inside(pts) == self._left_is_inside, 1.0, -1.0)
        return s_out, d_out * sign

    def _project(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rel = pts[:, None, :] - self._a[None, :, :]
        t = np.clip(np.einsum("mnk,nk->mn", rel, self._d) / self.seg_len**2, 0.0, 1.0)
        closest = rel - t[..., None] * self._d[None]
        dist2 = np.einsum("mnk,mnk->mn", closest, closest)
        seg = np.argmin(dist2, axis=1)
        rows = np.arange(len(pts))
        s = self.cum_s[seg] + t[rows, seg] * self.seg_len[seg]
        return s, np.sqrt(dist2[rows, seg])

    def _inside(self, pts: np.ndarray) -> np.ndarray:
        x, y = pts[:, 0:1], pts[:, 1:2]
        x0, y0 = self._a[None, :, 0], self._a[None, :, 1]
        x1, y1 = x0 + self._d[None, :, 0], y0 + self._d[None, :, 1]
        inside = np.zeros(len(pts), dtype=bool)
        for lo in range(0, len(pts), _CHUNK):
            sl = slice(lo, lo + _CHUNK)
            cond = (y0 > y[sl]) != (y1 > y[sl])
            with np.errstate(divide="ignore", invalid="ignore"):
                xc = x0 + (y[sl] - y0) * (x1 - x0) / (y1 - y0)
            inside[sl] = (np.count_nonzero(cond & (x[sl] < xc), axis=1) % 2) == 1
        return inside

    def point_at(self, s: float) -> tuple[np.ndarray, float]:
        """The wall point at arc length s (wrapped) and the heading of travel there (radians)."""
        s = float(s) % self.length
        seg = int(np.searchsorted(self.cum_s, s, side="right") - 1)
        seg = min(seg, len(self.seg_len) - 1)
        t = (s - self.cum_s[seg]) / self.seg_len[seg]
        d = self._d[seg]
        return self._a[seg] + t * d, math.atan2(d[1], d[0])

    def pose_at(self, s: float, offset_m: float) -> tuple[float, float, float]:
        """A pose (x, y, yaw) at arc length s, offset_m to the left of the wall, facing along it."""
        p, yaw = self.point_at(s)
        left = np.array([-math.sin(yaw), math.cos(yaw)])
        q = p + offset_m * left
        return float(q[0]), float(q[1]), yaw

    def heading_at(self, s: float, window_m: float = 0.0) -> float:
        """Heading of travel at s, averaged over +-window_m to smooth polyline kinks."""
        if window_m <= 0:
            return self.point_at(s)[1]
        a, _ = self.point_at(s - window_m)
        b, _ = self.point_at(s + window_m)
        return math.atan2(b[1] - a[1], b[0] - a[0])


def offset_curve(route: Route, offset: float, arc_step_deg: float = 10.0) -> np.ndarray:
    """Points at `offset` to the left of the wall; arcs round the corners that turn away."""
    v = route.vertices
    n = len(v)
    out: list[np.ndarray] = []
    for i in range(n):
        a = v[i] - v[i - 1]
        b = v[(i + 1) % n] - v[i]
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        na, nb = np.array([-a[1], a[0]]), np.array([-b[1], b[0]])
        turn = math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b))
        if turn < -1e-6:  # the wall turns right, away from the robot: go round on an arc
            steps = max(1, math.ceil(abs(math.degrees(turn)) / arc_step_deg))
            start = math.atan2(na[1], na[0])
            for q in np.linspace(start, start + turn, steps + 1):
                out.append(v[i] + offset * np.array([math.cos(q), math.sin(q)]))
        else:
            miter = (na + nb) / np.linalg.norm(na + nb)
            out.append(v[i] + offset * miter / max(math.cos(turn / 2), 0.2))
    return np.array(out)
