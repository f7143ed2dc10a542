"""VHIP orbital energy and kinematically constrained cubic trajectories (2-20, chapter 4).

Under a virtual constraint z = f(x) the VHIP conserves the orbital energy (Eq. 2-20)

    E = ½ẋ² f̄(x)² + g x² f(x) − 3g ∫_{x_f}^{x} f(ξ) ξ dξ,   f̄(x) = f(x) − f'(x) x.

Koolen et al. take f cubic, f(x) = c0 + c1 x + c2 x² + c3 x³, and solve four linear
conditions for c (Eq. 4-2): final height f(0) = z_f, initial height f(x0) = z0, initial
direction f'(x0) = ż0/ẋ0, and conservation of E between x0 and the final point x_f = 0
reached with horizontal velocity ẋ_f (Eqs. 4-1, 4-3 to 4-5). ẋ_f = 0 is a capture
trajectory; chapter 4 leaves ẋ_f free and searches it so that the cubic respects a
maximum height (Algorithm 1) or a maximum leg length (Algorithm 2).

Coordinates are chapter 4's: x0 < 0 is the CoM position relative to the base (m),
ẋ0 > 0 (m/s), heights in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import _validate as check
from vhip_wbc.pendulum.lip import G_DEFAULT

FINAL_CONDITIONS = ("height", "gradient")


@dataclass(frozen=True)
class CubicTrajectory:
    """A cubic height trajectory f(x) with its boundary conditions (SI units)."""

    coefficients: tuple[float, float, float, float]  #: (c0, c1, c2, c3), f in m, x in m
    x0: float  #: initial horizontal position, m (< 0)
    xd0: float  #: initial horizontal velocity, m/s
    z0: float  #: initial height, m
    zd0: float  #: initial vertical velocity, m/s
    z_f: float  #: final height used in the energy row, m
    xd_f: float  #: final horizontal velocity at x = 0, m/s
    final: str  #: "height" (Eq. 4-2) or "gradient" (Eq. 4-8)
    g: float = G_DEFAULT
    iterations: int = 0  #: search steps of Algorithm 1/2 (0 for a direct solve)

    def height(self, x: np.ndarray) -> np.ndarray:
        """f(x) in m."""
        c0, c1, c2, c3 = self.coefficients
        x = np.asarray(x, dtype=float)
        return c0 + x * (c1 + x * (c2 + x * c3))

    def slope(self, x: np.ndarray) -> np.ndarray:
        """f'(x), dimensionless."""
        _, c1, c2, c3 = self.coefficients
        x = np.asarray(x, dtype=float)
        return c1 + x * (2.0 * c2 + 3.0 * c3 * x)

    def curvature(self, x: np.ndarray) -> np.ndarray:
        """f''(x) in 1/m."""
        _, _, c2, c3 = self.coefficients
        return 2.0 * c2 + 6.0 * c3 * np.asarray(x, dtype=float)

    def leg_length(self, x: np.ndarray) -> np.ndarray:
        """Virtual leg length l(x) = √(f(x)² + x²) in m (Eq. 4-12)."""
        x = np.asarray(x, dtype=float)
        return np.sqrt(self.height(x) ** 2 + x**2)

    def energy(self) -> float:
        """The conserved orbital energy of this trajectory, from its initial state (m³/s²)."""
        return vhip_orbital_energy(self.x0, self.xd0, self.coefficients, self.g)

    def horizontal_velocity(self, x: np.ndarray) -> np.ndarray:
        """ẋ(x) in m/s from energy conservation (Eq. 2-20); NaN where ẋ² < 0."""
        x = np.asarray(x, dtype=float)
        potential = self.g * x**2 * self.height(x) - 3.0 * self.g * _moment_integral(self.coefficients, x)
        fbar = self.height(x) - self.slope(x) * x
        squared = 2.0 * (self.energy() - potential) / fbar**2
        return np.sqrt(np.where(squared >= 0.0, squared, np.nan))

    def vertical_acceleration(self, x: np.ndarray) -> np.ndarray:
        """z̈ along the trajectory in m/s²: z̈ = (f f'' ẋ² + g x f')/f̄ (from z = f(x) and 3-1)."""
        x = np.asarray(x, dtype=float)
        f, fp, fpp = self.height(x), self.slope(x), self.curvature(x)
        xd = self.horizontal_velocity(x)
        return (f * fpp * xd**2 + self.g * x * fp) / (f - fp * x)


def _moment_integral(c: tuple[float, float, float, float], x: np.ndarray) -> np.ndarray:
    """∫_0^x f(ξ) ξ dξ = Σ c_i x^{i+2}/(i+2)."""
    c0, c1, c2, c3 = c
    return x**2 * (c0 / 2.0 + x * (c1 / 3.0 + x * (c2 / 4.0 + x * c3 / 5.0)))


def vhip_orbital_energy(
    x: float, xd: float, coefficients: tuple[float, float, float, float], g: float = G_DEFAULT
) -> float:
    """VHIP orbital energy (Eq. 2-20) with x_f = 0, for the cubic f of ``coefficients``.

    With f = z0 constant it reduces to z0²·E_LIP (Eq. 2-7):
    ½ẋ² z0² + g x² z0 − (3/2) g z0 x² = z0² (½ẋ² − g x²/(2 z0)). Units m³/s².
    """
    c0, c1, c2, c3 = (float(v) for v in coefficients)
    f = c0 + x * (c1 + x * (c2 + x * c3))
    fbar = f - (c1 + x * (2.0 * c2 + 3.0 * c3 * x)) * x
    return 0.5 * xd**2 * fbar**2 + g * x**2 * f - 3.0 * g * float(_moment_integral((c0, c1, c2, c3), x))


def _check_state(x0: float, xd0: float, z0: float, g: float) -> tuple[float, float, float, float]:
    x0 = check.finite("x0", x0)
    if x0 >= 0.0:
        raise PendulumInputError(f"x0: must be negative (m, CoM behind the base), got {check.fmt(x0)}")
    return (
        x0,
        check.positive("xd0", xd0, "m/s"),
        check.positive("z0", z0, "m"),
        check.positive("g", g, "m/s²"),
    )


def _constraint_system(x0: float, xd0: float, z0: float, zd0: float, final: str, g: float) -> np.ndarray:
    """The constraint matrix A of Eq. 4-2 (final="height") or Eq. 4-8 (final="gradient")."""
    if final not in FINAL_CONDITIONS:
        raise PendulumInputError(f"final: must be one of {FINAL_CONDITIONS}, got {final!r}")
    first_row = [1.0, 0.0, 0.0, 0.0] if final == "height" else [0.0, 1.0, 0.0, 0.0]
    return np.array(
        [
            first_row,
            [1.0, x0, x0**2, x0**3],
            [0.0, 1.0, 2.0 * x0, 3.0 * x0**2],
            [1.5 * g * x0**2, g * x0**3, 0.75 * g * x0**4, 0.6 * g * x0**5],
        ]
    )


def _energy_constant(x0: float, xd0: float, z0: float, zd0: float, g: float) -> float:
    """The ẋ_f-free part of k (Eq. 4-4): ½ẋ0² f̄(x0)² + g x0² z0, with f'(x0) = ż0/ẋ0."""
    return 0.5 * (xd0 * z0 - zd0 * x0) ** 2 + g * x0**2 * z0


def cubic_trajectory(
    x0: float,
    xd0: float,
    z0: float,
    z_f: float,
    xd_f: float = 0.0,
    zd0: float = 0.0,
    final: str = "height",
    zd_f: float = 0.0,
    g: float = G_DEFAULT,
) -> CubicTrajectory:
    """Koolen's cubic height trajectory, with a final velocity ẋ_f (Eqs. 4-1 to 4-8).

    ``final="height"``: first row f(0) = z_f (Eq. 4-2); ``xd_f = 0`` is Koolen's capture
    trajectory. ``final="gradient"``: first row f'(0) = ż_f/ẋ_f (Eqs. 4-6 to 4-8, with the
    thesis's wish ż_f = 0 by default; its printed "z_f/ẋ_f" reads as a lost dot). As in
    the thesis, z_f still enters the energy row k, so with this row the velocity reached
    at x = 0 is ẋ_f·z_f/f(0).
    """
    x0, xd0, z0, g = _check_state(x0, xd0, z0, g)
    z_f = check.positive("z_f", z_f, "m")
    xd_f = check.non_negative("xd_f", xd_f, "m/s")
    zd0 = check.finite("zd0", zd0)
    if final == "gradient" and xd_f == 0.0:
        raise PendulumInputError("xd_f: must be positive with final='gradient' (f'(0) = ż_f/ẋ_f), got 0")
    matrix = _constraint_system(x0, xd0, z0, zd0, final, g)
    first = z_f if final == "height" else check.finite("zd_f", zd_f) / xd_f
    k = _energy_constant(x0, xd0, z0, zd0, g) - 0.5 * z_f**2 * xd_f**2
    c = np.linalg.solve(matrix, np.array([first, z0, zd0 / xd0, k]))
    return CubicTrajectory(tuple(float(v) for v in c), x0, xd0, z0, zd0, z_f, xd_f, final, g)


def final_velocity_lip(x0: float, xd0: float, z0: float, g: float = G_DEFAULT) -> float:
    """ẋ_f,lip = √(ẋ0² − g x0²/z0) in m/s (Eq. 4-9), the initial guess of Algorithm 1."""
    x0, xd0, z0, g = _check_state(x0, xd0, z0, g)
    squared = xd0**2 - g / z0 * x0**2
    if squared <= 0.0:
        raise PendulumInputError(
            f"x0: must be closer to the base than the LIP capture point "
            f"(-{xd0 * math.sqrt(z0 / g):.4g} m), got {check.fmt(x0)}"
        )
    return math.sqrt(squared)


def final_velocity_zmax(x0: float, xd0: float, z0: float, z_max: float, g: float = G_DEFAULT) -> float:
    """ẋ_f,zmax in m/s (Eq. 4-10): final velocity after the x_cp,zmax impact + flight + LIP.

    Clipped at 0 when that trajectory would stop before the base.
    """
    x0, xd0, z0, g = _check_state(x0, xd0, z0, g)
    z_max = check.above("z_max", z_max, "z0", z0, "m")
    zd_impact = math.sqrt(2.0 * g * (z_max - z0))
    xd_impact = xd0 + x0 / z0 * zd_impact
    squared = xd_impact**2 - g / z_max * (x0 + zd_impact / g * xd_impact) ** 2
    return math.sqrt(max(squared, 0.0))


def _local_maximum(c0: float, c1: float, c2: float, c3: float) -> float | None:
    """x of the cubic's local maximum (Algorithm 1, line 4), or None if it has none."""
    if c3 == 0.0:
        return -c1 / (2.0 * c2) if c2 < 0.0 else None
    disc = 4.0 * c2 * c2 - 12.0 * c3 * c1
    if disc <= 0.0:
        return None
    return (-2.0 * c2 - math.sqrt(disc)) / (6.0 * c3)  # the local max for either sign of c3


def _cubic_peak(c: list[float], x0: float, z0: float) -> float:
    """Highest f on the part after x0: f(x0), f(0) and the local maximum if it lies beyond x0."""
    c0, c1, c2, c3 = c
    peak = max(z0, c0)
    x_lm = _local_maximum(c0, c1, c2, c3)
    if x_lm is not None and x_lm >= x0:
        peak = max(peak, c0 + x_lm * (c1 + x_lm * (c2 + x_lm * c3)))
    return peak


def _leg_peak(c: list[float], x0: float, z0: float) -> float:
    """Highest l(x)² = f(x)² + x² on the part after x0 (exact roots, see Algorithm 2 notes)."""
    f = np.polynomial.Polynomial(c)
    squared = f * f + np.polynomial.Polynomial([0.0, 0.0, 1.0])
    derivative = squared.deriv()
    candidates = [x0, 0.0]
    for root in derivative.roots():
        if abs(root.imag) < 1e-12 and root.real >= x0 and squared.deriv(2)(root.real) < 0.0:
            candidates.append(root.real)
    return float(max(squared(np.array(candidates))))


def _inverse3(m: list[list[float]]) -> list[list[float]]:
    """Inverse of a 3×3 matrix by cofactors (plain floats: cheaper than numpy at this size)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    co = [
        [e * i - f * h, c * h - b * i, b * f - c * e],
        [f * g - d * i, a * i - c * g, c * d - a * f],
        [d * h - e * g, b * g - a * h, a * e - b * d],
    ]
    det = a * co[0][0] + b * co[1][0] + c * co[2][0]
    return [[v / det for v in row] for row in co]


def _search_final_velocity(x0, xd0, z0, zd0, z_f, final, zd_f, g, n, start, step, feasible, bound_name):
    """The search loop shared by Algorithms 1 and 2.

    The first row of Eq. 4-2 / 4-8 fixes c0 = z_f (or c1 = ż_f/ẋ_f); the other three
    rows form a constant 3×3 system in the remaining coefficients whose right-hand side
    is affine in ẋ_f² (through k, Eq. 4-5), so it is inverted once, not per step.
    """
    if final not in FINAL_CONDITIONS:
        raise PendulumInputError(f"final: must be one of {FINAL_CONDITIONS}, got {final!r}")
    fixed = 0 if final == "height" else 1
    free = [j for j in range(4) if j != fixed]
    rows = [
        [1.0, x0, x0**2, x0**3],
        [0.0, 1.0, 2.0 * x0, 3.0 * x0**2],
        [1.5 * g * x0**2, g * x0**3, 0.75 * g * x0**4, 0.6 * g * x0**5],
    ]
    inverse = _inverse3([[row[j] for j in free] for row in rows])
    fixed_column = [row[fixed] for row in rows]
    k_const = _energy_constant(x0, xd0, z0, zd0, g)
    rhs_const = [z0, zd0 / xd0, k_const]
    max_steps = 4 * n  # up to three times past ẋ_f,lip
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inverse
    f0, f1, f2 = fixed_column
    r0, r1, k_part = rhs_const
    half_zf2 = 0.5 * z_f * z_f
    for i in range(max_steps + 1):
        xd_f = start + i * step
        if final == "gradient":
            if xd_f <= 0.0:
                continue
            value = zd_f / xd_f
        else:
            value = z_f
        b0, b1, b2 = r0 - f0 * value, r1 - f1 * value, k_part - half_zf2 * xd_f * xd_f - f2 * value
        u = i00 * b0 + i01 * b1 + i02 * b2
        v = i10 * b0 + i11 * b1 + i12 * b2
        w = i20 * b0 + i21 * b1 + i22 * b2
        c = [value, u, v, w] if fixed == 0 else [u, value, v, w]
        if feasible(c):
            return CubicTrajectory(tuple(c), x0, xd0, z0, zd0, z_f, xd_f, final, g, iterations=i)
    raise PendulumInputError(
        f"{bound_name}: no final velocity up to {start + max_steps * step:.4g} m/s keeps the cubic "
        f"within it (x0 = {check.fmt(x0)} m, ẋ0 = {check.fmt(xd0)} m/s, z0 = {check.fmt(z0)} m)"
    )


def height_constrained_trajectory(
    x0: float,
    xd0: float,
    z0: float,
    z_max: float,
    zd0: float = 0.0,
    final: str = "height",
    zd_f: float = 0.0,
    n: int = 30,
    g: float = G_DEFAULT,
) -> CubicTrajectory:
    """Algorithm 1: the cubic with z_f = z_max whose height stays ≤ z_max after x0.

    ẋ_f is searched on the grid ẋ_f,zmax + i·α, α = (ẋ_f,lip − ẋ_f,zmax)/N (Eqs. 4-9 to
    4-11), from the impact bound (4-10) upwards: the first ẋ_f whose cubic does not
    exceed z_max on the part after x0 is returned, i.e. the most decelerating one on
    the grid. (The thesis's listing starts at ẋ_f,lip, which already satisfies the
    test; starting at ẋ_f,zmax reproduces its Fig. 4-1 value, see the README.) The peak
    test takes f(x0), f(0) and the cubic's local maximum (line 4) when it lies beyond
    x0; a cubic without a local maximum is monotone and needs no peak.
    """
    x0, xd0, z0, g = _check_state(x0, xd0, z0, g)
    z_max = check.above("z_max", z_max, "z0", z0, "m")
    n = int(check.positive("n", n, "steps"))
    high = final_velocity_lip(x0, xd0, z0, g)
    low = final_velocity_zmax(x0, xd0, z0, z_max, g)
    tol = 1e-12 * z_max
    return _search_final_velocity(
        x0,
        xd0,
        z0,
        check.finite("zd0", zd0),
        z_max,
        final,
        check.finite("zd_f", zd_f),
        g,
        n,
        low,
        (high - low) / n,
        lambda c: _cubic_peak(c, x0, z0) <= z_max + tol,
        "z_max",
    )


def leg_length_constrained_trajectory(
    x0: float,
    xd0: float,
    z0: float,
    l_max: float,
    z_f: float,
    zd0: float = 0.0,
    final: str = "height",
    zd_f: float = 0.0,
    n: int = 30,
    g: float = G_DEFAULT,
) -> CubicTrajectory:
    """Algorithm 2: the cubic ending at z_f whose leg length √(f² + x²) stays ≤ l_max (4-12).

    Same search as Algorithm 1, with the impact bound (4-10) evaluated at z_max = l_max
    (no trajectory under l ≤ l_max can rise above l_max). The peak of l² is found from
    the exact roots of d(f² + x²)/dx: the thesis's approximation f² ≈ Σ c_n² x^{2n}
    (4-16, 4-17) has only negative roots in x², so it never locates a peak.
    """
    x0, xd0, z0, g = _check_state(x0, xd0, z0, g)
    l_start = math.hypot(x0, z0)
    l_max = check.above("l_max", l_max, "the initial leg length", l_start, "m")
    z_f = check.positive("z_f", z_f, "m")
    if z_f > l_max:
        raise PendulumInputError(f"z_f: must not exceed l_max ({check.fmt(l_max)} m), got {check.fmt(z_f)}")
    n = int(check.positive("n", n, "steps"))
    high = final_velocity_lip(x0, xd0, z0, g)
    low = final_velocity_zmax(x0, xd0, z0, l_max, g)
    limit = l_max**2 * (1.0 + 1e-12)
    return _search_final_velocity(
        x0,
        xd0,
        z0,
        check.finite("zd0", zd0),
        z_f,
        final,
        check.finite("zd_f", zd_f),
        g,
        n,
        low,
        (high - low) / n,
        lambda c: _leg_peak(c, x0, z0) <= limit,
        "l_max",
    )
