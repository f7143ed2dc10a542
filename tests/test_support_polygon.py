"""Support polygon: convex hull, signed distance and the CoP clamp (Eq. 2-12, section 5-1)."""

from __future__ import annotations

import numpy as np

from vhip_wbc.control.support_polygon import SupportPolygon


def _dense_boundary(poly: SupportPolygon, n: int = 2000) -> np.ndarray:
    v = poly.vertices_xy
    w = np.roll(v, -1, axis=0)
    t = np.linspace(0.0, 1.0, n)[:, None, None]
    return (v[None] + t * (w - v)[None]).reshape(-1, 2)


def test_hull_contains_every_point_and_is_counter_clockwise():
    rng = np.random.default_rng(3)
    for _ in range(20):
        pts = rng.normal(size=(8, 2))
        poly = SupportPolygon.from_points(pts)
        assert all(poly.signed_distance(p) >= -1e-12 for p in pts)
        v = poly.vertices_xy
        area2 = np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
        assert area2 > 0  # counter-clockwise


def test_signed_distance_and_clamp_against_a_dense_boundary():
    rng = np.random.default_rng(4)
    feet = np.array([[0.15, 0.195], [0.15, 0.055], [-0.09, 0.055], [-0.09, 0.195]])
    poly = SupportPolygon.from_points(np.vstack([feet, feet * [1, -1]]))
    boundary = _dense_boundary(poly)
    for p in rng.uniform(-0.4, 0.4, size=(200, 2)):
        dist = np.min(np.hypot(*(boundary - p).T))
        sd = poly.signed_distance(p)
        assert abs(abs(sd) - dist) < 2e-4
        q, saturated = poly.clamp(p)
        if sd >= 0:
            assert not saturated and np.allclose(q, p)
        else:
            assert saturated
            assert abs(poly.signed_distance(q)) < 1e-12  # on the boundary
            assert np.hypot(*(q - p)) <= dist + 1e-9  # and the closest point of it
