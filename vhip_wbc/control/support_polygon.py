"""The support polygon: convex hull of the contact points in contact (world xy, m).

Used by the ICP controller to clamp the desired CoP (Eq. 2-12 with r_cop,d kept inside
the polygon, section 5-1) and by the outcome monitor (polygon margin).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vhip_wbc.control import kernels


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
        a = np.ascontiguousarray(self.vertices_xy, dtype=float)
        k = a.shape[0]
        e, n, e_sq = np.empty((k, 2)), np.empty((k, 2)), np.empty(k)
        kernels.polygon_edges(a, e, n, e_sq)  # outward normals of a CCW polygon
        object.__setattr__(self, "_start", a)
        object.__setattr__(self, "_edge", e)
        object.__setattr__(self, "_normal", n)
        object.__setattr__(self, "_edge_sq", e_sq)

    @staticmethod
    def from_points(points_xy: np.ndarray, mask: np.ndarray | None = None) -> SupportPolygon:
        """Hull of ``points_xy`` (k, ≥2) — of the rows ``mask`` selects, all rows if it
        selects none (compiled monotone chain, the same vertices as :func:`convex_hull`)."""
        # C-contiguous (the callers pass column slices): one compiled signature of the hull
        # for every caller, not a second one for strided arrays (≈ 0.5 s of compilation once)
        pts = np.ascontiguousarray(points_xy, dtype=float)
        if pts.ndim != 2 or pts.shape[0] == 0:
            return SupportPolygon(convex_hull(pts))
        if mask is None:
            mask = _ALL.get(pts.shape[0])
            if mask is None:
                mask = _ALL.setdefault(pts.shape[0], np.zeros(pts.shape[0], dtype=np.bool_))
        return SupportPolygon(kernels.convex_hull_xy(pts, mask))

    @property
    def centroid_xy(self) -> np.ndarray:
        return self.vertices_xy.mean(axis=0)

    def _closest_boundary_points(self, p: np.ndarray) -> np.ndarray:
        t = np.clip(((p - self._start) * self._edge).sum(axis=1) / self._edge_sq, 0.0, 1.0)
        return self._start + t[:, None] * self._edge

    def signed_distance(self, p_xy: np.ndarray) -> float:
        """Distance from ``p_xy`` to the boundary, positive inside, negative outside (m)."""
        return kernels.polygon_signed_distance(self._start, self._edge, self._normal, self._edge_sq,
                                               float(p_xy[0]), float(p_xy[1]))

    def clamp(self, p_xy: np.ndarray) -> tuple[np.ndarray, bool]:
        """Closest point of the polygon to ``p_xy``, and whether ``p_xy`` was outside
        (the CoP saturated on the polygon's edge, the activation condition of section 5-1).
        """
        out = np.empty(2)
        outside = kernels.polygon_clamp(self._start, self._edge, self._normal, self._edge_sq,
                                        float(p_xy[0]), float(p_xy[1]), out)
        return out, bool(outside)


#: "no row selected" masks (= all rows) by point count
_ALL: dict[int, np.ndarray] = {}
