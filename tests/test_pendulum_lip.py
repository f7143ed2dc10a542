"""LIP closed forms (Eqs. 2-7 to 2-11)."""

import math

import numpy as np
import pytest

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import lip


def test_capture_point_zeroes_orbital_energy():
    # Eq. 2-8 is E_LIP = 0 (2-7) solved for x
    x_cp = lip.lip_capture_point(1.05, 0.8)
    assert lip.lip_orbital_energy(-x_cp, 0.8, 1.05) == pytest.approx(0.0, abs=1e-14)
    assert x_cp == pytest.approx(math.sqrt(1.05 / 9.81) * 0.8)


def test_orbital_energy_is_conserved_along_lip_motion():
    z0, g = 0.9, 9.81
    w = math.sqrt(g / z0)
    t = np.linspace(0.0, 1.0, 11)
    x = -0.3 * np.cosh(w * t) + 0.5 / w * np.sinh(w * t)  # exact LIP solution (2-3)
    xd = -0.3 * w * np.sinh(w * t) + 0.5 * np.cosh(w * t)
    energies = [lip.lip_orbital_energy(a, b, z0, g) for a, b in zip(x, xd, strict=True)]
    assert np.ptp(energies) < 1e-12


def test_icp_dynamics_and_solution_agree():
    z0, g = 1.0, 9.81
    com, vel = np.array([0.02, -0.01]), np.array([0.3, 0.1])
    xi0 = lip.instantaneous_capture_point(com, vel, z0, g)
    assert np.allclose(xi0, com + vel / math.sqrt(g / z0))
    r = np.array([0.05, 0.0])
    # Eq. 2-11 solves 2-10: compare with a finite difference of the solution
    t, h = 0.3, 1e-6
    numeric = (lip.icp_at_time(t + h, xi0, r, z0) - lip.icp_at_time(t - h, xi0, r, z0)) / (2 * h)
    assert np.allclose(numeric, lip.icp_velocity(lip.icp_at_time(t, xi0, r, z0), r, z0), atol=1e-7)
    assert np.allclose(lip.icp_at_time(0.0, xi0, r, z0), xi0)
    # an ICP on the CMP stays there (capture)
    assert np.allclose(lip.icp_at_time(np.array([0.0, 2.0]), r, r, z0), [r, r])


def test_bad_height_is_rejected():
    with pytest.raises(PendulumInputError, match="z0: must be positive"):
        lip.lip_capture_point(0.0, 1.0)
