"""Swing-foot trajectory: minimum-jerk horizontal motion and a two-piece vertical lift.

Over the single support of duration T, with s = t/T ∈ [0, 1]:

* horizontal: p_xy = p0 + (p1 − p0) σ(s / s_h), σ = 10 s³ − 15 s⁴ + 6 s⁵ (zero velocity
  and acceleration at liftoff and at s_h), held at p1 after s_h = ``horizontal_end``
  (0.85): the foot is over its foothold before it comes down, so a touchdown a little
  early (tracking lag in z) does not land it short;
* vertical: up to ``swing_height_m`` above the straight line p0_z → p1_z at s = 1/2 and
  down again, each half a quintic with zero velocity and acceleration at its ends.

Velocities and accelerations are the analytic derivatives (world frame, m, m/s, m/s²),
the feed-forward of the Table A-1 swing-foot task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _quintic(s: float) -> tuple[float, float, float]:
    """σ, dσ/ds, d²σ/ds² of the minimum-jerk blend on [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    s2, s3 = s * s, s * s * s
    return (
        10 * s3 - 15 * s3 * s + 6 * s3 * s2,
        30 * s2 - 60 * s3 + 30 * s2 * s2,
        60 * s - 180 * s2 + 120 * s3,
    )


@dataclass(frozen=True)
class SwingTrajectory:
    """From ``start_in_world_m`` to ``end_in_world_m`` in ``duration_s``, apex ``height_m``."""

    start_in_world_m: np.ndarray
    end_in_world_m: np.ndarray
    duration_s: float
    height_m: float = 0.1
    horizontal_end: float = 0.85

    def evaluate(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at ``t_s`` since liftoff (clamped to [0, T])."""
        T = self.duration_s
        s = min(max(t_s / T, 0.0), 1.0)
        p0, p1 = self.start_in_world_m, self.end_in_world_m
        d = p1 - p0
        th = T * self.horizontal_end
        sig, dsig, ddsig = _quintic(t_s / th)
        pos = p0 + d * sig
        vel = d * (dsig / th)
        acc = d * (ddsig / (th * th))
        pos[2], vel[2], acc[2] = p0[2] + (p1[2] - p0[2]) * s, (p1[2] - p0[2]) / T, 0.0
        # vertical bump: up on [0, 1/2], down on [1/2, 1]
        if s < 0.5:
            b, db, ddb = _quintic(2.0 * s)
            k = 2.0
        else:
            b, db, ddb = _quintic(2.0 * (1.0 - s))
            k = -2.0
        h = self.height_m
        pos[2] += h * b
        vel[2] += h * db * k / T
        acc[2] += h * ddb * 4.0 / (T * T)
        return pos, vel, acc
