"""Unilateral-contact and height-constrained capture regions (sections 3-1, 3-2, Lemma 1)."""

import math

import numpy as np
import pytest

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import capture, lip, profile_capture_gain

G = 9.81


@pytest.mark.parametrize("z0,xd0", [(1.0, 1.0), (0.8, 0.4), (1.1, 2.0)])
def test_ballistic_bound_is_sqrt2_lip(z0, xd0):
    assert capture.ballistic_touchdown(z0, xd0) == pytest.approx(
        math.sqrt(2.0) * lip.lip_capture_point(z0, xd0), rel=1e-14
    )
    low, high = capture.unilateral_capture_region(z0, xd0)
    assert low == 0.0 and high == capture.ballistic_touchdown(z0, xd0)


@pytest.mark.parametrize(
    "z0,zmin,zmax,xd0", [(1.0, 0.7, 1.1, 1.0), (1.0, 0.935, 1.065, 0.5), (1.1, 0.2, 3.0, 1.3)]
)
def test_bounds_are_ordered_inside_unilateral_region(z0, zmin, zmax, xd0):
    b = capture.height_bounds(z0, zmin, zmax, xd0)
    assert 0.0 < b.zmax_bound < b.lip < b.zmin_bound < b.ballistic


def test_bounds_tend_to_lip_and_to_region_edges():
    z0, xd0 = 1.0, 1.0
    x_lip = lip.lip_capture_point(z0, xd0)
    assert capture.zmax_bound(z0, z0 + 1e-10, xd0) == pytest.approx(x_lip, rel=1e-4)
    assert capture.zmin_bound(z0, z0 - 1e-10, xd0) == pytest.approx(x_lip, rel=1e-4)
    # no height limits: the unilateral region (0, x_bal) of Eq. 3-7
    assert capture.zmin_bound(z0, 1e-9, xd0) == pytest.approx(
        capture.ballistic_touchdown(z0, xd0), rel=1e-3
    )
    assert capture.zmax_bound(z0, 1e9, xd0) < 1e-3


def test_zmax_bound_matches_its_construction():
    # Eqs. 3-9 to 3-13: impact, ballistic rise to z_max, LIP capture at z_max
    z0, zmax, xd0 = 1.0, 1.1, 1.0
    x_cp = capture.zmax_bound(z0, zmax, xd0)
    dz_impact = math.sqrt(2 * G * (zmax - z0))
    xd_after = xd0 - x_cp / z0 * dz_impact
    x_apex = -x_cp + dz_impact / G * xd_after
    assert x_apex + xd_after * math.sqrt(zmax / G) == pytest.approx(0.0, abs=1e-12)


def _impact_then_lip_capture(z: float, xd: float, zd: float) -> float:
    """Distance behind the base from which the mass is captured when an impact at height z
    stops its vertical velocity zd < 0, then the LIP at z takes over (the thesis's method,
    written out from momentum alone): the ground force acts along the leg (base → CoM),
    so its impulse changes (ẋ, ż) by λ (x, z) with λ = −zd / z; with x = −d the mass
    leaves the impact at ẋ0 − λ d and is captured iff −d + (ẋ0 − λ d)·√(z/g) = 0."""
    lam = -zd / z
    t_lip = math.sqrt(z / G)
    # −d + (xd − λ d) t_lip = 0, solved for d by bisection (no closed form retyped)
    lo, hi = 0.0, 10.0 * xd * t_lip
    for _ in range(200):
        d = 0.5 * (lo + hi)
        if -d + (xd - lam * d) * t_lip > 0.0:  # the ICP is still beyond the base: farther
            lo = d
        else:
            hi = d
    return 0.5 * (lo + hi)


def test_zmin_bound_matches_its_construction():
    # Eqs. 3-22, 3-23: a free fall to z_min (ẋ constant), then an impact that stops the fall
    # and the LIP capture at z_min — integrated here from the fall and momentum, not from
    # the package's own impact function
    for z0, zmin, xd0 in ((1.0, 0.7, 1.0), (1.1, 0.95, 0.6), (0.9, 0.3, 1.4)):
        fall_time = math.sqrt(2 * (z0 - zmin) / G)
        after = _impact_then_lip_capture(zmin, xd0, -G * fall_time)
        assert capture.zmin_bound(z0, zmin, xd0) == pytest.approx(fall_time * xd0 + after, rel=1e-9)


def test_impact_capture_point_without_fall_is_lip():
    assert capture.impact_capture_point(1.0, 1.0, 0.0) == pytest.approx(
        lip.lip_capture_point(1.0, 1.0)
    )
    assert capture.impact_capture_point(1.0, 1.0, -1.0) < lip.lip_capture_point(1.0, 1.0)
    # Eq. 3-21 against the impact written out from momentum (any height, speed, fall)
    for z, xd, zd in ((1.0, 1.0, -1.0), (0.8, 0.5, -0.3), (1.2, 1.7, -2.5)):
        assert capture.impact_capture_point(z, xd, zd) == pytest.approx(
            _impact_then_lip_capture(z, xd, zd), rel=1e-9)


def _random_profile(rng, z0, zmin, zmax):
    """A smooth height profile z(t) on [0, T] with ż(0) = ż(T) = 0, or None if inadmissible."""
    duration = rng.uniform(0.05, 1.2)
    a = rng.normal(0.0, 0.04, 3)
    b = rng.uniform(zmin - z0, zmax - z0)
    k = np.arange(1, 4)

    def height(t):
        s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)[..., None]
        return (
            z0
            + np.sum(a * (1 - np.cos(2 * np.pi * k * s)), axis=-1)
            + b * (3 * s[..., 0] ** 2 - 2 * s[..., 0] ** 3)
        )

    def acceleration(t):
        s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)[..., None]
        wave = np.sum(a * (2 * np.pi * k / duration) ** 2 * np.cos(2 * np.pi * k * s), axis=-1)
        return wave + b * (6 - 12 * s[..., 0]) / duration**2

    grid = np.linspace(0.0, duration, 2001)
    z, zdd = height(grid), acceleration(grid)
    if z.min() < zmin or z.max() > zmax or zdd.min() < -G:
        return None
    return height, acceleration, duration


def test_lemma1_random_height_trajectories_stay_inside_bounds():
    """Lemma 1: with z_min ≤ z ≤ z_max, ż0 = 0 and z̈ ≥ −g, x_cp ∈ [x_cp,zmax, x_cp,zmin]."""
    rng = np.random.default_rng(1)
    z0, zmin, zmax, xd0 = 1.0, 0.7, 1.1, 1.0
    bounds = capture.height_bounds(z0, zmin, zmax, xd0)
    tested, positions = 0, []
    while tested < 150:
        profile = _random_profile(rng, z0, zmin, zmax)
        if profile is None:
            continue
        tested += 1
        positions.append(profile_capture_gain(*profile, n_steps=1500) * xd0)
    positions = np.array(positions)
    assert np.all(positions > bounds.zmax_bound)
    assert np.all(positions < bounds.zmin_bound)
    # the sample really explores both sides of the LIP point
    assert positions.min() < bounds.lip < positions.max()


def test_constant_profile_gives_lip_capture_point():
    gain = profile_capture_gain(lambda t: np.full_like(t, 0.9), lambda t: np.zeros_like(t), 0.5)
    assert gain == pytest.approx(math.sqrt(0.9 / G), rel=1e-12)


@pytest.mark.parametrize(
    "call,message",
    [
        (lambda: capture.zmin_bound(1.0, 1.2, 1.0), "z_min: must be below z0 (1.0 m), got 1.2"),
        (lambda: capture.zmax_bound(1.0, 0.9, 1.0), "z_max: must be above z0 (1.0 m), got 0.9"),
        (lambda: capture.zmin_bound(1.0, -0.1, 1.0), "z_min: must be positive (m), got -0.1"),
        (lambda: capture.height_bounds(1.0, 0.9, 1.1, 0.0), "xd0: must be positive (m/s), got 0.0"),
        (lambda: capture.ballistic_touchdown(1.0, 1.0, g=-9.81), "g: must be positive"),
    ],
)
def test_meaningless_arguments_raise(call, message):
    with pytest.raises(PendulumInputError) as info:
        call()
    assert str(info.value).startswith(message)
