"""The support polygon: convex hull of the contact points in contact (world xy, m).

Used by the ICP controller to clamp the desired CoP (Eq. 2-12 with r_cop,d kept inside
the polygon, section 5-1) and by the outcome monitor (polygon margin).
"""

from __future__ import annotations

from dataclasses import dataclass, field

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
    """A convex polygon with counter-clockwise ``vertices_xy`` (k, 2) in world (m).

    Its edges (start points, edge vectors, outward unit normals) are computed once at
    construction; the queries below run every control tick.
    """

    vertices_xy: np.ndarray
    _start: np.ndarray = field(init=False, repr=False, compare=False)
    _edge: np.ndarray = field(init=False, repr=False, compare=False)
    _normal: np.ndarray = field(init=False, repr=False, compare=False)
    _edge_sq: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = self.vertices_xy
        e = np.concatenate([a[1:], a[:1]]) - a
        n = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward normals of a CCW polygon
        n /= np.sqrt((n * n).sum(axis=1))[:, None]
        object.__setattr__(self, "_start", a)
        object.__setattr__(self, "_edge", e)
        object.__setattr__(self, "_normal", n)
        object.__setattr__(self, "_edge_sq", (e * e).sum(axis=1))

    @staticmethod
    def from_points(points_xy: np.ndarray) -> SupportPolygon:
        return SupportPolygon(convex_hull(points_xy))

    @property
    def centroid_xy(self) -> np.ndarray:
        return self.vertices_xy.mean(axis=0)

    def _closest_boundary_points(self, p: np.ndarray) -> np.ndarray:
        t = np.clip(((p - self._start) * self._edge).sum(axis=1) / self._edge_sq, 0.0, 1.0)
        return self._start + t[:, None] * self._edge

    def signed_distance(self, p_xy: np.ndarray) -> float:
        """Distance from ``p_xy`` to the boundary, positive inside, negative outside (m)."""
        p = np.asarray(p_xy, dtype=float)
        d = ((p - self._start) * self._normal).sum(axis=1)  # > 0: outside the edge's line
        if d.max() <= 0.0:
            return float(-d.max())
        gap = self._closest_boundary_points(p) - p
        return -float(np.sqrt((gap * gap).sum(axis=1)).min())

    def clamp(self, p_xy: np.ndarray) -> tuple[np.ndarray, bool]:
        """Closest point of the polygon to ``p_xy``, and whether ``p_xy`` was outside
        (the CoP saturated on the polygon's edge, the activation condition of section 5-1).
        """
        p = np.asarray(p_xy, dtype=float)
        if self.signed_distance(p) >= 0.0:
            return p.copy(), False
        q = self._closest_boundary_points(p)
        gap = q - p
        return q[int(np.argmin((gap * gap).sum(axis=1)))], True
