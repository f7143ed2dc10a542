"""VHIP orbital energy (2-20), Koolen's cubic (4-2, 4-8) and Algorithms 1 and 2."""

import numpy as np
import pytest

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import lip
from vhip_wbc.pendulum import orbital_energy as oe

G = 9.81


def test_constant_height_energy_is_scaled_lip_energy():
    z0 = 0.95
    for x, xd in [(-0.2, 0.7), (0.1, -0.3), (-0.4, 0.2)]:
        assert oe.vhip_orbital_energy(x, xd, (z0, 0, 0, 0)) == pytest.approx(
            z0**2 * lip.lip_orbital_energy(x, xd, z0), rel=1e-12
        )


def _integrate_on_constraint(traj, steps=20000):
    """RK4 of ẍ = (g + z̈)/z·x with z = f(x), z̈ from the constraint, from x0 to just before 0."""

    def accel(x, xd):
        f, fp, fpp = traj.height(x), traj.slope(x), traj.curvature(x)
        zdd = (f * fpp * xd**2 + G * x * fp) / (f - fp * x)
        return (G + zdd) / f * x

    x, xd = traj.x0, traj.xd0
    h = 0.6 / steps
    xs, vs = [x], [xd]
    for _ in range(steps):
        if x > -1e-3:
            break
        k1 = (xd, accel(x, xd))
        k2 = (xd + 0.5 * h * k1[1], accel(x + 0.5 * h * k1[0], xd + 0.5 * h * k1[1]))
        k3 = (xd + 0.5 * h * k2[1], accel(x + 0.5 * h * k2[0], xd + 0.5 * h * k2[1]))
        k4 = (xd + h * k3[1], accel(x + h * k3[0], xd + h * k3[1]))
        x += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        xd += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        xs.append(x)
        vs.append(xd)
    return np.array(xs), np.array(vs)


def test_energy_is_conserved_along_the_dynamics_and_predicts_velocity():
    traj = oe.cubic_trajectory(-0.25, 1.0, 1.0, z_f=1.05, xd_f=0.5)
    xs, vs = _integrate_on_constraint(traj)
    energies = [
        oe.vhip_orbital_energy(a, b, traj.coefficients) for a, b in zip(xs, vs, strict=True)
    ]
    assert np.ptp(energies) < 1e-8 * abs(energies[0])
    assert np.allclose(vs, traj.horizontal_velocity(xs), rtol=1e-7)
    # Eq. 4-1: the energy at x = 0 is ½ ẋ_f² f(0)²
    assert traj.horizontal_velocity(0.0) == pytest.approx(0.5, rel=1e-12)


def test_koolen_cubic_with_zero_final_velocity_is_a_capture_trajectory():
    traj = oe.cubic_trajectory(-0.3, 1.0, 1.0, z_f=1.0)
    assert traj.height(-0.3) == pytest.approx(1.0) and traj.slope(-0.3) == pytest.approx(
        0.0, abs=1e-12
    )
    assert traj.height(0.0) == pytest.approx(1.0)
    # oracle: the dynamics on the constraint integrated (RK4), not the energy formula —
    # the mass moves towards the base without turning back, and its instantaneous capture
    # point x + ẋ √(z/g) tends to the base (a capture trajectory, ẋ_f = 0)
    xs, vs = _integrate_on_constraint(traj)
    assert np.all(vs > 0.0) and np.all(xs < 0.0)
    assert xs[-1] > -0.06  # 0.6 s later the mass is close to the base ...
    icp = xs[-1] + vs[-1] * np.sqrt(traj.height(xs[-1]) / G)
    assert abs(icp) < 0.01 * 0.3  # ... and its capture point is at the base
    assert np.allclose(vs, traj.horizontal_velocity(xs), rtol=1e-9)


def test_gradient_row_gives_flat_final_height():
    traj = oe.cubic_trajectory(-0.25, 1.0, 1.0, z_f=1.1, xd_f=0.55, final="gradient")
    assert traj.slope(0.0) == pytest.approx(0.0, abs=1e-12)
    # z_f stays in the energy row (thesis), so ẋ(0) = ẋ_f z_f / f(0): checked on the
    # integrated dynamics (RK4 up to 1 mm before the base), not on the energy formula
    xs, vs = _integrate_on_constraint(traj)
    assert xs[-1] > -1.1e-3
    assert vs[-1] == pytest.approx(0.55 * 1.1 / traj.height(0.0), rel=1e-4)


def test_algorithm1_reproduces_figure_4_1():
    traj = oe.height_constrained_trajectory(-0.25, 1.0, 1.0, 1.1)
    alpha = (
        oe.final_velocity_lip(-0.25, 1.0, 1.0) - oe.final_velocity_zmax(-0.25, 1.0, 1.0, 1.1)
    ) / 30
    # the thesis prints 0.552 m/s; its listing reports ẋ_f after one more increment α
    assert traj.xd_f == pytest.approx(0.552 - alpha, abs=1e-3)
    assert traj.xd_f + alpha == pytest.approx(0.552, abs=1e-3)


def test_algorithm1_never_exceeds_zmax_after_x0():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(300):
        z0 = rng.uniform(0.8, 1.2)
        xd0 = rng.uniform(0.3, 2.0)
        x0 = -rng.uniform(0.2, 0.95) * lip.lip_capture_point(z0, xd0)
        z_max = z0 + rng.uniform(0.02, 0.3)
        final = rng.choice(["height", "gradient"])
        try:
            traj = oe.height_constrained_trajectory(x0, xd0, z0, z_max, final=str(final))
        except PendulumInputError:
            continue
        x = np.linspace(x0, 0.0, 2001)
        assert traj.height(x).max() <= z_max * (1 + 1e-9)
        assert traj.height(x0) == pytest.approx(z0)
        checked += 1
    assert checked > 250


def test_algorithm2_respects_leg_length_and_reproduces_figure_4_2():
    # Fig. 4-2: ẋ0 = 1.4, z0 = 1, z_f = 1, l_max = 1.15; the thesis's two x0 are not printed,
    # x0 = -0.25 and -0.35 give its ẋ_f = 1.107 and 0.724 m/s to within 3 mm/s
    for x0, expected in [(-0.25, 1.107), (-0.35, 0.724)]:
        traj = oe.leg_length_constrained_trajectory(x0, 1.4, 1.0, 1.15, 1.0)
        x = np.linspace(x0, 0.0, 4001)
        assert traj.leg_length(x).max() <= 1.15 * (1 + 1e-9)
        assert traj.xd_f == pytest.approx(expected, abs=5e-3)


def test_bad_inputs_raise():
    with pytest.raises(PendulumInputError, match="x0: must be negative"):
        oe.height_constrained_trajectory(0.1, 1.0, 1.0, 1.1)
    with pytest.raises(PendulumInputError, match="z_max: must be above z0"):
        oe.height_constrained_trajectory(-0.1, 1.0, 1.0, 0.9)
    with pytest.raises(PendulumInputError, match="x0: must be closer to the base than the LIP"):
        oe.height_constrained_trajectory(-0.5, 1.0, 1.0, 1.1)
    with pytest.raises(PendulumInputError, match="l_max: must be above the initial leg length"):
        oe.leg_length_constrained_trajectory(-0.3, 1.0, 1.0, 1.02, 1.0)
    with pytest.raises(PendulumInputError, match="final: must be one of"):
        oe.cubic_trajectory(-0.3, 1.0, 1.0, 1.0, final="slope")
