"""The rope pendulum of the ball push (thesis 5-2-3): drop height, dead-point speed, timing.

Pure functions of the rope length and the release offset (SI units), shared by the
scenario validation (the push window) and the MuJoCo ball push.
"""

from __future__ import annotations

import math

import numpy as np

from vhip_wbc.constants import GRAVITY_MPS2


def drop_height_m(rope_m: float, release_offset_m: float) -> float:
    """δz_ball of Eq. (5-11) (m): how far the ball falls from the release to the dead point."""
    return rope_m - math.sqrt(rope_m * rope_m - release_offset_m * release_offset_m)


def dead_point_speed_mps(rope_m: float, release_offset_m: float,
                         g: float = GRAVITY_MPS2) -> float:
    """ẋ_ball of Eq. (5-12) (m/s): √(2 g δz_ball)."""
    return math.sqrt(2.0 * g * drop_height_m(rope_m, release_offset_m))


def _agm(a: float, b: float) -> float:
    while abs(a - b) > 1e-15 * a:
        a, b = 0.5 * (a + b), math.sqrt(a * b)
    return a


def time_to_reach_s(rope_m: float, release_offset_m: float, gap_m: float = 0.0,
                    g: float = GRAVITY_MPS2) -> float:
    """Time (s) from the release at rest to the horizontal distance ``gap_m`` before the
    dead point: the quarter period √(l/g) K(sin(φ₀/2)) (K by the arithmetic-geometric
    mean) less the time from that point to the dead point (quadrature)."""
    phi0 = math.asin(release_offset_m / rope_m)
    k = math.sin(0.5 * phi0)
    quarter = math.sqrt(rope_m / g) * math.pi / (2.0 * _agm(1.0, math.sqrt(1.0 - k * k)))
    if gap_m <= 0.0:
        return quarter
    phig = math.asin(min(gap_m / rope_m, 1.0))
    phi = np.linspace(0.0, phig, 401)
    rate = np.sqrt(2.0 * g / rope_m * (np.cos(phi) - math.cos(phi0)))
    return quarter - float(np.trapezoid(1.0 / rate, phi))
