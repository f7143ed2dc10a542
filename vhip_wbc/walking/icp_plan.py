"""ICP reference trajectory from CMP knot points (thesis 2-2-2, Eq. 2-11).

The reference CMP r_cmp,r(t) is piecewise linear in time between knot points given by
the caller (the walking controller uses a heel and a toe knot per foothold, linear in
single support, and a straight transfer to the next foothold in double support). With
one knot held per foothold this is the traditional plan [25]; the thesis's own
experiments used IHMC's continuous CMP trajectories [24] (a documented simplification).

On a segment of duration T with r(t) = r_0 + v t the bounded solution of the ICP
dynamics ξ̇ = ω (ξ − r) (Eq. 2-10) is::

    ξ(t) = r(t) + v/ω + e^{ω (t − T)} (ξ_T − r_T − v/ω)                (Eq. 2-11 for v = 0)

so the ICP knots are integrated backwards from the last segment, whose end ICP is the
final CMP (the midpoint of the last two footholds: the robot comes to rest). The first
segment is a hold with a constant CMP r_h chosen so that the reference starts at the
measured ICP: r_h = (ξ_start − e^{−ωT} ξ_T) / (1 − e^{−ωT}). The planned CoM follows
ċ = ω (ξ_r − c) from the initial CoM (sampled at the control period), used for the
end-of-single-support predictions φ_f, δ_f of section 6-2-3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vhip_wbc.constants import GRAVITY_MPS2


@dataclass(frozen=True)
class CmpSegment:
    """CMP moving linearly from ``cmp_start`` to ``cmp_end`` over [t_start, t_start + duration]."""

    t_start_s: float
    duration_s: float
    cmp_start_xy_m: np.ndarray
    cmp_end_xy_m: np.ndarray


@dataclass(frozen=True)
class IcpReference:
    icp_xy_m: np.ndarray
    icp_vel_xy_mps: np.ndarray
    cmp_xy_m: np.ndarray


class IcpPlan:
    """ICP reference over a sequence of CMP segments at constant height ``z0_m``."""

    def __init__(
        self,
        segments: list[CmpSegment],
        z0_m: float,
        icp_start_xy_m: np.ndarray,
        com_start_xy_m: np.ndarray,
        com_dt_s: float = 0.002,
    ):
        self.omega = math.sqrt(GRAVITY_MPS2 / z0_m)
        w = self.omega
        self.t0 = np.array([s.t_start_s for s in segments])
        self.T = np.array([s.duration_s for s in segments])
        self.r0 = np.array([s.cmp_start_xy_m for s in segments], float)
        self.r1 = np.array([s.cmp_end_xy_m for s in segments], float)
        self.t_end_s = float(self.t0[-1] + self.T[-1])
        n = len(segments)
        self.xi_end = np.empty((n, 2))
        xi = self.r1[-1].copy()  # at rest over the final CMP
        for i in range(n - 1, 0, -1):
            self.xi_end[i] = xi
            xi = self._xi_at(i, 0.0, xi)
        # first segment: constant CMP that starts the reference at the measured ICP
        e = math.exp(-w * self.T[0])
        self.xi_end[0] = xi
        r_h = (np.asarray(icp_start_xy_m, float) - e * xi) / (1.0 - e)
        self.r0[0] = r_h
        self.r1[0] = r_h
        # planned CoM: ċ = ω (ξ_r − c), exact per step for ξ_r held over dt
        self.com_dt = com_dt_s
        ts = np.arange(0.0, self.t_end_s + com_dt_s, com_dt_s)
        com = np.empty((len(ts), 2))
        c = np.asarray(com_start_xy_m, float).copy()
        a = math.exp(-w * com_dt_s)
        for k, t in enumerate(ts):
            com[k] = c
            xi_r = self.reference(t).icp_xy_m
            c = xi_r + a * (c - xi_r)
        self._com = com

    def _xi_at(self, i: int, tau: float, xi_end: np.ndarray) -> np.ndarray:
        w, T = self.omega, self.T[i]
        v = (self.r1[i] - self.r0[i]) / T
        r = self.r0[i] + v * tau
        return r + v / w + math.exp(w * (tau - T)) * (xi_end - self.r1[i] - v / w)

    def segment_index(self, t_s: float) -> int:
        return int(np.clip(np.searchsorted(self.t0, t_s, side="right") - 1, 0, len(self.t0) - 1))

    def reference(self, t_s: float) -> IcpReference:
        """ξ_r, ξ̇_r and r_cmp,r at time ``t_s`` (held at the final values after the plan)."""
        if t_s >= self.t_end_s:
            r = self.r1[-1].copy()
            return IcpReference(r, np.zeros(2), r.copy())
        i = self.segment_index(t_s)
        tau = max(0.0, t_s - self.t0[i])
        w, T = self.omega, self.T[i]
        v = (self.r1[i] - self.r0[i]) / T
        r = self.r0[i] + v * tau
        xi = r + v / w + math.exp(w * (tau - T)) * (self.xi_end[i] - self.r1[i] - v / w)
        return IcpReference(xi, w * (xi - r), r)

    def com_at(self, t_s: float) -> np.ndarray:
        """Planned horizontal CoM (world, m) at ``t_s``."""
        k = int(np.clip(round(t_s / self.com_dt), 0, len(self._com) - 1))
        return self._com[k]
