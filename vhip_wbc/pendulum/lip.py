"""Linear inverted pendulum (LIP): capture point, ICP and orbital energy (section 2-1-4).

All functions are pure numpy. ``g`` is the gravitational acceleration in m/s²; heights
are CoM heights above the ground in m; positions are CoM positions relative to the
ground reference point (the pendulum base) in m.
"""

from __future__ import annotations

import numpy as np

from vhip_wbc.constants import GRAVITY_MPS2
from vhip_wbc.pendulum import _validate as check

G_DEFAULT = GRAVITY_MPS2  #: m/s², the thesis's value


def natural_frequency(z0: float, g: float = G_DEFAULT) -> float:
    """LIP natural frequency ω0 = √(g/z0) in 1/s (Eq. 2-3)."""
    z0 = check.positive("z0", z0, "m")
    g = check.positive("g", g, "m/s²")
    return float(np.sqrt(g / z0))


def lip_orbital_energy(x: float, xd: float, z0: float, g: float = G_DEFAULT) -> float:
    """LIP orbital energy E = ½ẋ² − g/(2z0)·x² in m²/s² (Eq. 2-7).

    E > 0: the mass crosses the base; E < 0: it turns back; E = 0: it comes to rest
    above the base (capture).
    """
    omega = natural_frequency(z0, g)
    return 0.5 * float(xd) ** 2 - 0.5 * omega**2 * float(x) ** 2


def lip_capture_point(z0: float, xd0: float, g: float = G_DEFAULT) -> float:
    """LIP capture point x_cp,lip = √(z0/g)·ẋ0 in m (Eq. 2-8), distance behind the base."""
    return float(xd0) / natural_frequency(z0, g)


def instantaneous_capture_point(
    com_xy: np.ndarray, com_velocity_xy: np.ndarray, z0: float, g: float = G_DEFAULT
) -> np.ndarray:
    """ICP ξ = c_xy + √(z0/g)·ċ_xy in m, in the frame of ``com_xy`` (Eq. 2-9)."""
    omega = natural_frequency(z0, g)
    return np.asarray(com_xy, dtype=float) + np.asarray(com_velocity_xy, dtype=float) / omega


def icp_velocity(icp_xy: np.ndarray, reference_point_xy: np.ndarray, z0: float, g: float = G_DEFAULT) -> np.ndarray:
    """ICP dynamics ξ̇ = √(g/z0)·(ξ − r) in m/s (Eq. 2-10); r is the CMP (or CoP)."""
    omega = natural_frequency(z0, g)
    return omega * (np.asarray(icp_xy, dtype=float) - np.asarray(reference_point_xy, dtype=float))


def icp_at_time(
    time_s: float | np.ndarray,
    icp0_xy: np.ndarray,
    reference_point_xy: np.ndarray,
    z0: float,
    g: float = G_DEFAULT,
) -> np.ndarray:
    """Solution of the ICP dynamics for a constant r: ξ(t) = e^{ω0 t}(ξ0 − r0) + r0 (Eq. 2-11).

    ``time_s`` may be an array of N times; the result then has shape (N, dim).
    """
    omega = natural_frequency(z0, g)
    r0 = np.asarray(reference_point_xy, dtype=float)
    xi0 = np.asarray(icp0_xy, dtype=float)
    growth = np.exp(omega * np.asarray(time_s, dtype=float))
    return np.multiply.outer(growth, xi0 - r0) + r0
