"""Route geometry: arc length, signed distance, fillets."""

from __future__ import annotations

import math

import numpy as np

from rdlnav.world.route import Route, expand_fillets


def test_clockwise_square_robot_outside_is_positive() -> None:
    route = Route(expand_fillets([(-4, 4), (4, 4), (4, -4), (-4, -4), (-4, 4)]))
    assert math.isclose(route.length, 32.0)
    s, d = route.project(np.array([[0.0, 5.0], [0.0, 3.0], [5.0, 0.0]]))
    assert np.allclose(d, [1.0, -1.0, 1.0])
    assert np.allclose(s, [4.0, 4.0, 12.0])
    x, y, yaw = route.pose_at(4.0, 1.0)
    assert np.allclose((x, y, yaw), (0.0, 5.0, 0.0))


def test_fillet_replaces_corner_with_tangent_arc() -> None:
    pts = expand_fillets([(-4, 4), (4, 4, 2.0), (4, -4), (-4, -4), (-4, 4)])
    route = Route(pts)
    # A quarter circle of radius 2 replaces 4 m of the two straights: pi*r/2 instead of 2r.
    assert math.isclose(route.length, 32 - 4 + math.pi, rel_tol=2e-3)
    _, d = route.project(np.array([[4.0, 4.0]]))
    assert math.isclose(d[0], 2 * math.sqrt(2) - 2, rel_tol=3e-2)  # chords lie inside the arc
