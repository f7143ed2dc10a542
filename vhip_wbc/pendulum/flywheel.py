"""LIP plus flywheel capture region with a bang-bang body torque (section 3-4-2).

Dimensionless throughout (Eqs. 3-32 to 3-36): time t' = t·√(g/z0), CMP offset
δx'_cmp = τ'_y. The body torque is a bang-bang law of two bangs of length δt'_bang
that accelerate, then stop, the flywheel within the allowed lunge θ_max.
"""

from __future__ import annotations

import math

from vhip_wbc.pendulum import _validate as check

#: I'_y of the upper body as a beam of half the mass rotating about the hip (Eq. 3-39).
BEAM_INERTIA_RATIO = (1.0 / 3.0) * 0.5

__all__ = ["BEAM_INERTIA_RATIO", "bang_time", "average_cmp_offset", "capture_region"]


def bang_time(inertia_ratio: float, theta_max_rad: float, cmp_offset_max: float) -> float:
    """δt'_bang = √(I'_y θ_max / δx'_cmp,max), dimensionless (Eq. 3-38)."""
    inertia_ratio = check.positive("inertia_ratio", inertia_ratio, "dimensionless")
    theta_max_rad = check.positive("theta_max_rad", theta_max_rad, "rad")
    cmp_offset_max = check.positive("cmp_offset_max", cmp_offset_max, "dimensionless")
    return math.sqrt(inertia_ratio * theta_max_rad / cmp_offset_max)


def average_cmp_offset(inertia_ratio: float, theta_max_rad: float, cmp_offset_max: float) -> float:
    """Effective CMP offset δx'_cmp = (1 − 2e^{−δt'} + e^{−2δt'})·δx'_cmp,max (Eq. 3-37)."""
    dt = bang_time(inertia_ratio, theta_max_rad, cmp_offset_max)
    return (1.0 - 2.0 * math.exp(-dt) + math.exp(-2.0 * dt)) * cmp_offset_max


def capture_region(
    xd0_prime: float, inertia_ratio: float, theta_max_rad: float, cmp_offset_max: float
) -> tuple[float, float]:
    """Dimensionless capture region [x'_lip − δx'_cmp, x'_lip + δx'_cmp] (Fig. 3-5).

    The LIP capture point x'_lip = ẋ'_0 shifted by the effective CMP offset either way.
    """
    xd0_prime = check.positive("xd0_prime", xd0_prime, "dimensionless")
    offset = average_cmp_offset(inertia_ratio, theta_max_rad, cmp_offset_max)
    return (xd0_prime - offset, xd0_prime + offset)
