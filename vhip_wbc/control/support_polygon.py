"""The support polygon: convex hull of the contact points in contact (world xy, m).

Used by the ICP controller to clamp the desired CoP (Eq. 2-12 with r_cop,d kept inside
the polygon, section 5-1) and by the outcome monitor (polygon margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (k, 2) points."""
    arr = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    arr = arr[np.lexsort((arr[:, 1], arr[:, 0]))]
    pts = [(float(x), float(y)) for x, y in arr]
    if len(pts) <= 2:
        return arr

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple] = []
    for p in reversed(pts):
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

    def _edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a = self.vertices_xy
        b = np.concatenate([a[1:], a[:1]])
        e = b - a
        n = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward normals of a CCW polygon
        n /= np.sqrt((n * n).sum(axis=1))[:, None]
        return a, e, n

    def signed_distance(self, p_xy: np.ndarray) -> float:
        """Distance from ``p_xy`` to the boundary, positive inside, negative outside (m)."""
        a, e, n = self._edges()
        rel = np.asarray(p_xy, dtype=float) - a
        d = (rel * n).sum(axis=1)  # > 0: outside the edge's line
        if d.max() <= 0.0:
            return float(-d.max())
        t = np.clip((rel * e).sum(axis=1) / (e * e).sum(axis=1), 0.0, 1.0)
        gap = rel - t[:, None] * e
        return -float(np.sqrt((gap * gap).sum(axis=1)).min())

    def clamp(self, p_xy: np.ndarray, margin_m: float = 0.0) -> tuple[np.ndarray, bool]:
        """Closest point of the polygon (shrunk by ``margin_m``) to ``p_xy``.

        Returns the clamped point and whether clamping happened (the CoP is saturated on
        the polygon's edge, the activation condition of section 5-1).
        """
        p = np.asarray(p_xy, dtype=float)
        if self.signed_distance(p) >= margin_m:
            return p.copy(), False
        poly = self
        if margin_m > 0.0:
            c = self.centroid_xy
            poly = SupportPolygon(c + (self.vertices_xy - c) * _shrink_factor(self.vertices_xy, c, margin_m))
        a, e, _ = poly._edges()
        rel = p - a
        t = np.clip((rel * e).sum(axis=1) / (e * e).sum(axis=1), 0.0, 1.0)
        q = a + t[:, None] * e
        gap = q - p
        k = int(np.argmin((gap * gap).sum(axis=1)))
        return q[k], True


def _shrink_factor(v: np.ndarray, c: np.ndarray, margin: float) -> float:
    poly = SupportPolygon(v)
    inner = poly.signed_distance(c)
    return max(0.0, (inner - margin) / inner) if inner > 0 else 0.0
