"""Dimensionless forms (Eqs. 3-32 to 3-36) and the LIP + flywheel region (3-37 to 3-39)."""

import math

import pytest

from vhip_wbc.pendulum import bangbang, capture, dimensionless, flywheel


@pytest.mark.parametrize("scale", [0.5, 1.7, 3.0])
@pytest.mark.parametrize("z_bound_ratio", [1.065, 0.9])
def test_scaling_height_and_velocity_together_leaves_x_prime_unchanged(scale, z_bound_ratio):
    g, zdd = 9.81, 2.4
    reference = dimensionless.capture_position(z_bound_ratio, zdd / g, 1.0)
    z0 = scale
    xd0 = math.sqrt(g * z0)  # ẋ'0 = 1
    x_cp = bangbang.capture_position(z0, z_bound_ratio * z0, zdd, xd0, g)
    assert dimensionless.position(x_cp, z0) == pytest.approx(reference, rel=1e-9)
    bounds = capture.height_bounds(z0, 0.9 * z0, 1.065 * z0, xd0, g)
    ratio = dimensionless.bounds(0.9, 1.065, 1.0)
    assert bounds.zmax_bound / z0 == pytest.approx(ratio.zmax_bound, rel=1e-12)
    assert bounds.zmin_bound / z0 == pytest.approx(ratio.zmin_bound, rel=1e-12)


def test_dimensionless_lip_point_is_velocity():
    assert dimensionless.bounds(0.9, 1.1, 0.7).lip == pytest.approx(0.7)
    assert dimensionless.velocity(math.sqrt(9.81 * 1.2), 1.2) == pytest.approx(1.0)
    assert dimensionless.vertical_acceleration(2.4525) == pytest.approx(0.25)


def test_torque_is_cmp_offset():
    m, z0, g = 127.3, 1.0, 9.81
    tau = 50.0
    offset_m = tau / (m * g)  # CMP offset from the CoP: τ/F_z (2-1, 2-2)
    assert dimensionless.torque(tau, m, z0, g) == pytest.approx(offset_m / z0)
    assert dimensionless.cmp_position(0.05, offset_m, z0) == pytest.approx(
        0.05 / z0 + offset_m / z0
    )
    assert dimensionless.inertia(m * z0**2 / 6.0, m, z0) == pytest.approx(
        flywheel.BEAM_INERTIA_RATIO
    )


def _bang_bang_flywheel(inertia: float, tau: float, dt_bang: float, n: int = 200000):
    """Integrate (dimensionless, ω = 1) a flywheel under +τ' for δt' then −τ' for δt', and
    the ICP ξ̇' = ξ' − x'_cmp with the CMP shifted by the same τ' (Eqs. 2-1, 3-33):
    returns (θ at the end, θ̇ at the end, the constant CMP offset with the same effect on
    the ICP, i.e. ξ0 − ξ(T) e^{−T} for ξ0 = 0)."""
    h = 2.0 * dt_bang / n
    theta = omega = xi = 0.0
    for k in range(n):  # exact per step for piecewise-constant inputs
        r = tau if (k + 0.5) * h < dt_bang else -tau
        theta += omega * h + 0.5 * (r / inertia) * h * h
        omega += (r / inertia) * h
        xi = math.exp(h) * xi - (math.exp(h) - 1.0) * r
    return theta, omega, -xi * math.exp(-2.0 * dt_bang)


def test_flywheel_bang_bang_offset():
    assert flywheel.BEAM_INERTIA_RATIO == pytest.approx(1.0 / 6.0)  # (1/3)·(1/2) m l² / (m z0²)
    inertia, theta_max, tau = 1 / 6, 0.5, 0.05
    dt = flywheel.bang_time(inertia, theta_max, tau)
    offset = flywheel.average_cmp_offset(inertia, theta_max, tau)
    # oracle: the two bangs integrated — the flywheel stops exactly at the allowed lunge
    # and the ICP moves as under a constant CMP offset equal to the effective offset
    theta, omega, equivalent = _bang_bang_flywheel(inertia, tau, dt)
    assert theta == pytest.approx(theta_max, rel=1e-6)
    assert omega == pytest.approx(0.0, abs=1e-9)
    assert offset == pytest.approx(equivalent, rel=1e-6)
    assert 0.0 < offset < 0.05
    low, high = flywheel.capture_region(1.0, 1 / 6, 0.5, 0.05)
    assert low == pytest.approx(1.0 - offset) and high == pytest.approx(1.0 + offset)
    # a heavier body or a larger lunge lets the torque act longer: larger effective offset
    assert flywheel.average_cmp_offset(1 / 3, 0.5, 0.05) > offset
