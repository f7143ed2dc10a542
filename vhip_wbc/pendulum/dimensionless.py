"""Dimensionless VHIP and LIP+flywheel quantities (section 3-4, Eqs. 3-32 to 3-36).

Lengths are scaled by z0, velocities by √(g z0), accelerations by g, inertia by m z0²
and torques by m g z0. A dimensionless capture position depends only on the
dimensionless arguments, so the dimensional functions evaluated with z0 = 1 and g = 1
*are* the dimensionless forms: :func:`capture_position` and :func:`capture_velocity`.
"""

from __future__ import annotations

import math

from vhip_wbc.pendulum import _validate as check
from vhip_wbc.pendulum import bangbang
from vhip_wbc.pendulum.capture import HeightBounds, height_bounds
from vhip_wbc.pendulum.lip import G_DEFAULT


def position(x: float, z0: float) -> float:
    """x' = x/z0 (Eq. 3-32)."""
    return float(x) / check.positive("z0", z0, "m")


def velocity(xd: float, z0: float, g: float = G_DEFAULT) -> float:
    """ẋ' = ẋ/√(g z0) (Eq. 3-32)."""
    return float(xd) / math.sqrt(check.positive("g", g, "m/s²") * check.positive("z0", z0, "m"))


def height(z: float, z0: float) -> float:
    """z' = z/z0 (Eq. 3-33)."""
    return float(z) / check.positive("z0", z0, "m")


def vertical_acceleration(zdd: float, g: float = G_DEFAULT) -> float:
    """z̈' = z̈/g (Eq. 3-33)."""
    return float(zdd) / check.positive("g", g, "m/s²")


def inertia(inertia_kgm2: float, mass_kg: float, z0: float) -> float:
    """I'_y = I_y/(m z0²) (Eq. 3-34)."""
    return float(inertia_kgm2) / (check.positive("mass_kg", mass_kg, "kg") * check.positive("z0", z0, "m") ** 2)


def torque(torque_nm: float, mass_kg: float, z0: float, g: float = G_DEFAULT) -> float:
    """τ'_y = τ_y/(m g z0) (Eq. 3-34); equal to the CMP offset δx'_cmp (Eq. 3-36)."""
    return float(torque_nm) / (check.positive("mass_kg", mass_kg, "kg") * g * check.positive("z0", z0, "m"))


def cmp_position(cop_x: float, cmp_offset_x: float, z0: float) -> float:
    """x'_cmp = x'_cop + δx'_cmp with δx'_cmp = τ'_y (Eqs. 3-35, 3-36); inputs in m."""
    return position(cop_x, z0) + position(cmp_offset_x, z0)


def bounds(z_min_ratio: float, z_max_ratio: float, xd0_prime: float = 1.0) -> HeightBounds:
    """Dimensionless height-constrained bounds (3-17, 3-24) for z'_min < 1 < z'_max."""
    return height_bounds(1.0, z_min_ratio, z_max_ratio, xd0_prime, g=1.0)


def capture_position(z_bound_ratio: float, zdd_ratio: float, xd0_prime: float = 1.0) -> float:
    """Dimensionless force-constrained capture position x'_cp (Fig. 3-4 left).

    ``z_bound_ratio`` = z'_max (> 1) or z'_min (< 1); ``zdd_ratio`` = z̈'_c = z̈_c/g.
    """
    return bangbang.capture_position(1.0, z_bound_ratio, zdd_ratio, xd0_prime, g=1.0)


def capture_velocity(z_bound_ratio: float, zdd_ratio: float, x0_prime: float = 1.0) -> float:
    """Dimensionless capture velocity ẋ'_0 whose capture position is x'_0 (Fig. 3-4 right)."""
    return bangbang.capture_velocity(1.0, z_bound_ratio, zdd_ratio, x0_prime, g=1.0)
