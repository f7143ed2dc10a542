"""VHIP capture regions under unilateral-contact and height constraints (sections 3-1, 3-2).

Convention of chapter 3: the mass starts at x0 < 0 behind the base with ẋ0 > 0 and
ż0 = 0; a capture position is reported as the positive distance x_cp = −x0 in m.
These are the closed forms built from impacts, ballistic flights and LIP capture
trajectories; Lemma 1 says x_cp,zmax and x_cp,zmin bound every capture position
reachable with z_min ≤ z ≤ z_max.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import _validate as check
from vhip_wbc.pendulum.lip import G_DEFAULT, lip_capture_point


def ballistic_time(z0: float, g: float = G_DEFAULT) -> float:
    """Time of a free fall from z0 to the ground, t_bal = √(2 z0/g) in s (Eq. 3-4)."""
    z0 = check.positive("z0", z0, "m")
    g = check.positive("g", g, "m/s²")
    return math.sqrt(2.0 * z0 / g)


def ballistic_touchdown(z0: float, xd0: float, g: float = G_DEFAULT) -> float:
    """Ballistic touchdown point x_bal = ẋ0·√(2 z0/g) = √2·x_cp,lip in m (Eqs. 3-5, 3-6)."""
    xd0 = check.positive("xd0", xd0, "m/s")
    return xd0 * ballistic_time(z0, g)


def unilateral_capture_region(z0: float, xd0: float, g: float = G_DEFAULT) -> tuple[float, float]:
    """Open interval (0, x_bal) of capture positions under z̈ ≥ −g only, in m (Eqs. 3-3, 3-7)."""
    return (0.0, ballistic_touchdown(z0, xd0, g))


def impact_capture_point(z0: float, xd0: float, zd0: float, g: float = G_DEFAULT) -> float:
    """Impact-influenced capture point x_cp,I = z0·ẋ0/(√(z0 g) − ż0) in m (Eq. 3-21).

    An impact at the start drives the vertical velocity ż0 (m/s, usually < 0) to zero,
    which changes ẋ0 by −x/z·δż (Eq. 3-2); then the LIP capture point applies.
    """
    z0 = check.positive("z0", z0, "m")
    xd0 = check.positive("xd0", xd0, "m/s")
    g = check.positive("g", g, "m/s²")
    zd0 = check.finite("zd0", zd0)
    limit = math.sqrt(z0 * g)
    if zd0 >= limit:
        raise PendulumInputError(f"zd0: must be below √(z0·g) ({limit:.4g} m/s), got {check.fmt(zd0)}")
    return z0 * xd0 / (limit - zd0)


def zmax_bound(z0: float, z_max: float, xd0: float, g: float = G_DEFAULT) -> float:
    """Maximum-height constrained capture point x_cp,zmax in m (Eq. 3-17).

    A vertical impact δż_I = √(2 g δz_max) (3-9) at the start, a ballistic flight to the
    apex at z_max, then the LIP capture point at z_max. It is the closest capture
    position for z ≤ z_max (Lemma 1).
    """
    z0 = check.positive("z0", z0, "m")
    z_max = check.above("z_max", z_max, "z0", z0, "m")
    xd0 = check.positive("xd0", xd0, "m/s")
    g = check.positive("g", g, "m/s²")
    dz = z_max - z0
    numerator = z0 * (math.sqrt(2.0 * dz) + math.sqrt(z_max))
    denominator = math.sqrt(g) * (z0 + 2.0 * dz + math.sqrt(2.0 * z_max * dz))
    return numerator / denominator * xd0


def zmin_bound(z0: float, z_min: float, xd0: float, g: float = G_DEFAULT) -> float:
    """Minimum-height constrained capture point x_cp,zmin in m (Eq. 3-24).

    A ballistic fall from z0 to z_min (3-22), then an impact that stops the fall and the
    impact-influenced capture point at z_min (3-23). It is the farthest capture position
    for z ≥ z_min (Lemma 1).
    """
    z0 = check.positive("z0", z0, "m")
    z_min = check.positive("z_min", z_min, "m")
    z_min = check.below("z_min", z_min, "z0", z0, "m")
    xd0 = check.positive("xd0", xd0, "m/s")
    g = check.positive("g", g, "m/s²")
    dz = z0 - z_min
    fall = math.sqrt(2.0 * dz / g)
    after_impact = z_min / (math.sqrt(z_min * g) + math.sqrt(2.0 * g * dz))
    return (fall + after_impact) * xd0


@dataclass(frozen=True)
class HeightBounds:
    """Capture positions (m, distances behind the base) for one initial state.

    ``zmax_bound < lip < zmin_bound < ballistic`` (Lemma 1, Eq. 3-7).
    """

    lip: float  #: LIP capture point at z0 (Eq. 2-8)
    ballistic: float  #: unilateral-contact outer bound x_bal (Eq. 3-6)
    zmax_bound: float  #: closest position with z ≤ z_max (Eq. 3-17)
    zmin_bound: float  #: farthest position with z ≥ z_min (Eq. 3-24)

    def as_dict(self) -> dict[str, float]:
        return {
            "lip": self.lip,
            "ballistic": self.ballistic,
            "zmax_bound": self.zmax_bound,
            "zmin_bound": self.zmin_bound,
        }


def height_bounds(z0: float, z_min: float, z_max: float, xd0: float, g: float = G_DEFAULT) -> HeightBounds:
    """The height-constrained capture region [x_cp,zmax, x_cp,zmin] with its references."""
    return HeightBounds(
        lip=lip_capture_point(check.positive("z0", z0, "m"), check.positive("xd0", xd0, "m/s"), g),
        ballistic=ballistic_touchdown(z0, xd0, g),
        zmax_bound=zmax_bound(z0, z_max, xd0, g),
        zmin_bound=zmin_bound(z0, z_min, xd0, g),
    )
