"""Vertical-force constrained capture under the bang-bang height law (section 3-3).

The law (Eq. 3-29) applies z̈ = z̈_c,1 until t1, then z̈ = z̈_c,2 (opposite sign) until
t2, when the vertical velocity is zero again and the height equals the bound z_const;
then z stays constant. t1 solves Eq. 3-31 (closed form 3-30), t2 = (1 − z̈_c,1/z̈_c,2)·t1.

* ``z_bound > z0``: first bang up, z̈_c,1 = +z̈_c, z̈_c,2 = −min(z̈_c, g), z_const = z_max;
* ``z_bound < z0``: first bang down, z̈_c,1 = −min(z̈_c, g), z̈_c,2 = +z̈_c, z_const = z_min.

A negative bang stronger than g is clipped at −g (unilateral contact, Fig. 3-3).

Two ways to get the capture position x_cp (m, distance behind the base, ẋ0 > 0):

* :func:`capture_position_search`, as the thesis does: integrate (x, ẋ) with RK4 from
  x0 = −x_cp and search x_cp by bisection; a trial that stops (ẋ = 0) behind the base
  was too far, one that crosses the base too close (the thesis's cost x² at ẋ = 0).
* :func:`capture_position`, fast: the profile is a fixed function of time, so x is
  linear in (x0, ẋ0) and x_cp = ẋ0·gain; the gain comes from one integration of the
  fundamental solutions per (z0, z_bound, z̈_c, g) (:mod:`.height_profile`), cached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import _validate as check
from vhip_wbc.pendulum.capture import ballistic_touchdown
from vhip_wbc.pendulum.height_profile import capture_gain_from_transition, transition_matrix
from vhip_wbc.pendulum.lip import G_DEFAULT

#: RK4 steps per bang for the fundamental solutions (converged to ~1e-12 relative).
STEPS_PER_BANG = 400


@dataclass(frozen=True)
class BangBangProfile:
    """Height profile of the bang-bang law (Eqs. 3-29 to 3-31); SI units."""

    z0: float  #: initial height, m (ż0 = 0)
    z_bound: float  #: z_const: z_max (first bang up) or z_min (first bang down), m
    zdd_first: float  #: z̈_c,1, m/s²
    zdd_second: float  #: z̈_c,2, m/s², opposite sign
    t1: float  #: switch time, s (Eq. 3-30)
    t2: float  #: end of the second bang, s

    @property
    def z_switch(self) -> float:
        """Height at t1, m."""
        return self.z0 + 0.5 * self.zdd_first * self.t1**2

    @property
    def zd_switch(self) -> float:
        """Vertical velocity at t1, m/s."""
        return self.zdd_first * self.t1

    def acceleration(self, t: np.ndarray) -> np.ndarray:
        """z̈(t) in m/s² (Eq. 3-29); the Heaviside steps are right-continuous."""
        t = np.asarray(t, dtype=float)
        return np.where(t < self.t1, self.zdd_first, np.where(t < self.t2, self.zdd_second, 0.0))

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """ż(t) in m/s."""
        t = np.asarray(t, dtype=float)
        tau = np.clip(t - self.t1, 0.0, self.t2 - self.t1)
        return np.where(
            t < self.t1,
            self.zdd_first * t,
            np.where(t < self.t2, self.zd_switch + self.zdd_second * tau, 0.0),
        )

    def height(self, t: np.ndarray) -> np.ndarray:
        """z(t) in m."""
        t = np.asarray(t, dtype=float)
        tau = np.clip(t - self.t1, 0.0, self.t2 - self.t1)
        first = self.z0 + 0.5 * self.zdd_first * np.minimum(t, self.t1) ** 2
        second = self.z_switch + self.zd_switch * tau + 0.5 * self.zdd_second * tau**2
        return np.where(t < self.t1, first, second)

    def stiffness_at(self, t: float, g: float) -> float:
        """(g + z̈)/z at a scalar time, 1/s² (used by the thesis-style integrator)."""
        if t < self.t1:
            return (g + self.zdd_first) / (self.z0 + 0.5 * self.zdd_first * t * t)
        if t < self.t2:
            tau = t - self.t1
            z = self.z_switch + self.zd_switch * tau + 0.5 * self.zdd_second * tau * tau
            return (g + self.zdd_second) / z
        return g / self.z_bound


def bangbang_profile(z0: float, z_bound: float, zdd_c: float, g: float = G_DEFAULT) -> BangBangProfile:
    """The bang-bang profile from z0 (ż0 = 0) to rest at z_bound with bang magnitude z̈_c.

    Raises :class:`PendulumInputError` for non-positive heights, z_bound = z0 or a
    non-positive z̈_c.
    """
    z0 = check.positive("z0", z0, "m")
    z_bound = check.positive("z_bound", z_bound, "m")
    zdd_c = check.positive("zdd_c", zdd_c, "m/s²")
    g = check.positive("g", g, "m/s²")
    if z_bound == z0:
        raise PendulumInputError(
            f"z_bound: must differ from z0 ({check.fmt(z0)} m): above for a first bang up, "
            f"below for a first bang down, got {check.fmt(z_bound)}"
        )
    if z_bound > z0:
        first, second = zdd_c, -min(zdd_c, g)
    else:
        first, second = -min(zdd_c, g), zdd_c
    # Eq. 3-30: numerator and denominator share the sign of the first bang.
    t1 = math.sqrt(2.0 * (z_bound - z0) / (first - first**2 / second))
    t2 = (1.0 - first / second) * t1
    return BangBangProfile(z0, z_bound, first, second, t1, t2)


def _check_velocity(xd0: float) -> float:
    return check.positive("xd0", xd0, "m/s")


@lru_cache(maxsize=4096)
def _cached_gain(z0: float, z_bound: float, zdd_c: float, g: float, steps: int) -> float:
    profile = bangbang_profile(z0, z_bound, zdd_c, g)
    phase1 = transition_matrix(_phase_stiffness(profile.z0, 0.0, profile.zdd_first, g), 0.0, profile.t1, steps)
    phase2 = transition_matrix(
        _phase_stiffness(profile.z_switch, profile.zd_switch, profile.zdd_second, g),
        0.0,
        profile.t2 - profile.t1,
        steps,
    )
    return capture_gain_from_transition(phase2 @ phase1, profile.z_bound, g)


def _phase_stiffness(z_start: float, zd_start: float, zdd: float, g: float):
    """k(τ) = (g + z̈)/z(τ) for one bang, τ measured from the start of the bang."""

    def stiffness(tau: np.ndarray) -> np.ndarray:
        return (g + zdd) / (z_start + zd_start * tau + 0.5 * zdd * tau * tau)

    return stiffness


def capture_gain(z0: float, z_bound: float, zdd_c: float, g: float = G_DEFAULT) -> float:
    """x_cp/ẋ0 in s for the bang-bang law: one integration per argument set, then cached."""
    return _cached_gain(float(z0), float(z_bound), float(zdd_c), float(g), STEPS_PER_BANG)


def capture_position(z0: float, z_bound: float, zdd_c: float, xd0: float, g: float = G_DEFAULT) -> float:
    """Force-constrained capture position x_cp in m (section 3-3), fast method.

    ``z_bound`` above ``z0``: first bang up towards z_max; below: first bang down towards
    z_min. ``zdd_c`` is the bang magnitude z̈_c in m/s², ``xd0`` the initial horizontal
    velocity (m/s, > 0); ż0 = 0.
    """
    return capture_gain(z0, z_bound, zdd_c, g) * _check_velocity(xd0)


def capture_velocity(z0: float, z_bound: float, zdd_c: float, x0: float, g: float = G_DEFAULT) -> float:
    """Capture velocity in m/s: the ẋ0 whose force-constrained capture position is ``x0``.

    The inverse problem of Fig. 3-4 (right). ``x0`` is the distance behind the base (m, > 0).
    """
    return check.positive("x0", x0, "m") / capture_gain(z0, z_bound, zdd_c, g)


# --------------------------------------------------------------------------- thesis method


def _rk4_path(profile: BangBangProfile, x0: float, xd0: float, g: float, dt: float, t_max: float):
    """Yield (t, x, ẋ) after each fixed RK4 step; steps are aligned with t1 and t2."""
    x, v = x0, xd0
    bounds = [0.0, profile.t1, profile.t2, max(t_max, profile.t2)]
    for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
        if stop <= start:
            continue
        n = max(1, math.ceil((stop - start) / dt))
        h = (stop - start) / n
        end_of_phase = stop - 1e-12 * max(1.0, stop)  # evaluate k from inside the phase
        for i in range(n):
            ta = start + i * h
            ka = profile.stiffness_at(ta, g)
            kb = profile.stiffness_at(ta + 0.5 * h, g)
            kc = profile.stiffness_at(min(ta + h, end_of_phase), g)
            k1x, k1v = v, ka * x
            k2x, k2v = v + 0.5 * h * k1v, kb * (x + 0.5 * h * k1x)
            k3x, k3v = v + 0.5 * h * k2v, kb * (x + 0.5 * h * k2x)
            k4x, k4v = v + h * k3v, kc * (x + h * k3x)
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            yield ta + h, x, v


def _trial(profile: BangBangProfile, x0: float, xd0: float, g: float, dt: float, t_max: float) -> int:
    """+1: the mass crossed the base; −1: it stopped (ẋ = 0) behind it; 0: neither by t_max."""
    for _, x, v in _rk4_path(profile, x0, xd0, g, dt, t_max):
        if x >= 0.0:
            return 1
        if v <= 0.0:
            return -1
    return 0


def capture_position_search(
    z0: float,
    z_bound: float,
    zdd_c: float,
    xd0: float,
    g: float = G_DEFAULT,
    dt: float = 1e-3,
    rel_tol: float = 1e-9,
) -> float:
    """Force-constrained capture position in m by integration and bisection (the thesis's way).

    Bisection on x_cp over the unilateral region (0, x_bal] (Eq. 3-7). Each trial
    integrates the VHIP with fixed-step RK4 (step ≤ ``dt`` s, aligned with t1 and t2)
    until the mass stops (ẋ = 0 behind the base: x_cp too large) or crosses the base
    (x_cp too small). Slow (about a second); use :func:`capture_position` in loops.
    """
    profile = bangbang_profile(z0, z_bound, zdd_c, g)
    xd0 = _check_velocity(xd0)
    low, high = 0.0, ballistic_touchdown(z0, xd0, g)
    omega = math.sqrt(g / profile.z_bound)
    while high - low > rel_tol * high:
        mid = 0.5 * (low + high)
        # long enough for a trial within rel_tol of the capture position to reach its event
        t_max = profile.t2 + (math.log(1.0 / rel_tol) + 10.0) / omega
        outcome = _trial(profile, -mid, xd0, g, dt, t_max)
        if outcome > 0:
            low = mid
        elif outcome < 0:
            high = mid
        else:
            return mid
    return 0.5 * (low + high)


def simulate(
    profile: BangBangProfile,
    x0: float,
    xd0: float,
    duration_s: float,
    g: float = G_DEFAULT,
    dt: float = 1e-3,
) -> dict[str, np.ndarray]:
    """VHIP trajectory under ``profile`` from (x0, ẋ0): arrays t (s), x (m), xd (m/s), z (m)."""
    rows = [(0.0, x0, xd0)] + list(_rk4_path(profile, x0, xd0, g, dt, duration_s))
    t, x, xd = (np.array(column) for column in zip(*rows, strict=True))
    return {"t": t, "x": x, "xd": xd, "z": profile.height(t)}
