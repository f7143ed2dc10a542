"""The support polygon: convex hull of the contact points in contact (world xy, m).

Used by the ICP controller to clamp the desired CoP (Eq. 2-12 with r_cop,d kept inside
the polygon, section 5-1) and by the outcome monitor (polygon margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (k, 2) points."""
    pts = np.unique(np.asarray(points_xy, dtype=float).reshape(-1, 2), axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


@dataclass(frozen=True)
class SupportPolygon:
    """A convex polygon with counter-clockwise ``vertices_xy`` (k, 2) in world (m)."""

    vertices_xy: np.ndarray

    @staticmethod
    def from_points(points_xy: np.ndarray) -> SupportPolygon:
        return SupportPolygon(convex_hull(points_xy))

    @property
    def centroid_xy(self) -> np.ndarray:
        return self.vertices_xy.mean(axis=0)

    def signed_distance(self, p_xy: np.ndarray) -> float:
        """Distance from ``p_xy`` to the boundary, positive inside, negative outside (m)."""
        v = self.vertices_xy
        e = np.roll(v, -1, axis=0) - v
        n = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward normals (CCW polygon)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        d = np.einsum("ij,ij->i", np.asarray(p_xy) - v, n)  # >0 outside of edge line
        if np.all(d <= 0):
            return float(-d.max())
        return -float(np.min([_segment_distance(p_xy, a, b) for a, b in zip(v, v + e)]))

    def clamp(self, p_xy: np.ndarray, margin_m: float = 0.0) -> tuple[np.ndarray, bool]:
        """Closest point of the polygon (shrunk by ``margin_m``) to ``p_xy``.

        Returns the clamped point and whether clamping happened (the CoP is saturated on
        the polygon's edge, the activation condition of section 5-1).
        """
        p = np.asarray(p_xy, dtype=float)
        if self.signed_distance(p) >= margin_m:
            return p.copy(), False
        v = self.vertices_xy
        if margin_m > 0.0:
            c = self.centroid_xy
            v = c + (v - c) * _shrink_factor(v, c, margin_m)
        best, best_d = v[0], np.inf
        for a, b in zip(v, np.roll(v, -1, axis=0)):
            q = _closest_on_segment(p, a, b)
            d = float(np.hypot(*(q - p)))
            if d < best_d:
                best, best_d = q, d
        return best, True


def _shrink_factor(v: np.ndarray, c: np.ndarray, margin: float) -> float:
    poly = SupportPolygon(v)
    inner = poly.signed_distance(c)
    return max(0.0, (inner - margin) / inner) if inner > 0 else 0.0


def _closest_on_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0))
    return a + t * ab


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    q = _closest_on_segment(np.asarray(p, dtype=float), a, b)
    return float(np.hypot(*(q - p)))
