"""Force-constrained capture under the bang-bang height law (section 3-3, Figs. 3-3, 3-4)."""


import numpy as np
import pytest

from vhip_wbc.exceptions import PendulumInputError
from vhip_wbc.pendulum import bangbang, capture, lip

G = 9.81


@pytest.mark.parametrize("z_bound,zdd", [(1.065, 2.4), (0.935, 2.4), (1.3, 30.0), (0.7, 30.0)])
def test_profile_ends_at_rest_on_the_bound(z_bound, zdd):
    p = bangbang.bangbang_profile(1.0, z_bound, zdd)
    # Eq. 3-31 and t2 = (1 − z̈1/z̈2) t1: the second bang cancels the first bang's velocity
    assert p.height(np.array([p.t2]))[0] == pytest.approx(z_bound, abs=1e-12)
    assert p.velocity(np.array([p.t2 - 1e-12]))[0] == pytest.approx(0.0, abs=1e-9)
    assert np.sign(p.zdd_first) == np.sign(z_bound - 1.0) == -np.sign(p.zdd_second)
    # unilateral contact: a negative bang is clipped at −g (Fig. 3-3)
    assert min(p.zdd_first, p.zdd_second) >= -G
    assert max(abs(p.zdd_first), abs(p.zdd_second)) == zdd
    t = np.linspace(0.0, p.t2, 501)
    assert np.all((p.height(t) - 1.0) * np.sign(z_bound - 1.0) >= -1e-15)


@pytest.mark.parametrize(
    "z_bound,zdd,xd0",
    [(1.065, 2.4525, 1.0), (0.935, 2.4, 0.6), (1.2, 20.0, 1.0), (0.8, 4.0, 1.5), (1.1, 9.81, 0.3)],
)
def test_fast_method_agrees_with_integration_and_search(z_bound, zdd, xd0):
    fast = bangbang.capture_position(1.0, z_bound, zdd, xd0)
    searched = bangbang.capture_position_search(1.0, z_bound, zdd, xd0)
    assert fast == pytest.approx(searched, rel=1e-4)
    assert abs(fast - searched) / searched < 1e-7  # in practice they agree far better


def test_capture_position_really_captures():
    z0, zb, zdd, xd0 = 1.0, 1.065, 2.4, 1.0
    x_cp = bangbang.capture_position(z0, zb, zdd, xd0)
    p = bangbang.bangbang_profile(z0, zb, zdd)
    path = bangbang.simulate(p, -x_cp, xd0, duration_s=p.t2 + 2.0)
    assert np.all(path["xd"] > 0.0) and np.all(path["x"] < 0.0)
    assert abs(path["x"][-1]) < 5e-3 * x_cp and abs(path["xd"][-1]) < 2e-2 * xd0
    # 1 % closer: the mass stops behind the base; 1 % farther: it crosses
    assert np.any(bangbang.simulate(p, -1.01 * x_cp, xd0, p.t2 + 2.0)["xd"] < 0.0)
    assert np.any(bangbang.simulate(p, -0.99 * x_cp, xd0, p.t2 + 2.0)["x"] > 0.0)


def test_capture_position_is_proportional_to_velocity():
    a = bangbang.capture_position_search(1.0, 1.1, 5.0, 0.5)
    b = bangbang.capture_position_search(1.0, 1.1, 5.0, 1.5)
    assert b == pytest.approx(3.0 * a, rel=1e-7)


@pytest.mark.parametrize("z_bound", [1.02, 1.065, 1.2, 0.98, 0.935, 0.7])
def test_positions_move_monotonically_towards_the_height_bound(z_bound):
    """Fig. 3-3: larger z̈_c brings the capture position closer to the height bound."""
    z0, xd0 = 1.0, 1.0
    zdds = [0.5, 1.0, 2.4, 5.0, 9.81, 20.0, 50.0, 200.0, 2000.0]
    positions = np.array([bangbang.capture_position(z0, z_bound, a, xd0) for a in zdds])
    x_lip = lip.lip_capture_point(z0, xd0)
    if z_bound > z0:
        bound = capture.zmax_bound(z0, z_bound, xd0)
        assert np.all(np.diff(positions) < 0.0)
        assert np.all((positions > bound) & (positions < x_lip))
    else:
        bound = capture.zmin_bound(z0, z_bound, xd0)
        assert np.all(np.diff(positions) > 0.0)
        assert np.all((positions < bound) & (positions > x_lip))
    assert abs(positions[-1] - bound) < 0.02 * abs(bound - x_lip)  # impulsive limit: the bound


def test_valkyrie_force_constrained_position_is_about_4_percent_closer():
    """Section 5-2-4 / paper Fig. 4: z̈'_c = 1/4 and z'_max = 1.065: ~4 % closer than the LIPCP."""
    x_prime = bangbang.capture_position(1.0, 1.065, 0.25, 1.0, g=1.0)
    closer = 1.0 - x_prime / 1.0  # the LIP point is x' = 1 for ẋ'0 = 1
    assert 0.03 < closer < 0.05
    assert closer == pytest.approx(0.0369, abs=5e-4)


def test_capture_velocity_inverts_capture_position():
    z0, zb, zdd = 1.0, 1.065, 2.4
    v = bangbang.capture_velocity(z0, zb, zdd, 0.3)
    assert bangbang.capture_position_search(z0, zb, zdd, v) == pytest.approx(0.3, rel=1e-6)
    assert v > 0.3 / lip.lip_capture_point(z0, 1.0)  # height variation captures more


@pytest.mark.parametrize(
    "args,message",
    [
        ((1.0, 1.0, 2.4, 1.0), "z_bound: must differ from z0 (1.0 m)"),
        ((1.0, 1.1, 0.0, 1.0), "zdd_c: must be positive (m/s²), got 0.0"),
        ((1.0, -0.5, 2.0, 1.0), "z_bound: must be positive (m), got -0.5"),
        ((0.0, 1.1, 2.0, 1.0), "z0: must be positive (m), got 0.0"),
        ((1.0, 1.1, 2.0, -1.0), "xd0: must be positive (m/s), got -1.0"),
        ((1.0, 1.1, float("nan"), 1.0), "zdd_c: must be a finite number"),
    ],
)
def test_meaningless_arguments_raise(args, message):
    with pytest.raises(PendulumInputError) as info:
        bangbang.capture_position(*args)
    assert str(info.value).startswith(message)
    with pytest.raises(PendulumInputError):
        bangbang.capture_position_search(*args)


def test_capture_velocity_needs_positive_distance():
    with pytest.raises(PendulumInputError, match="x0: must be positive"):
        bangbang.capture_velocity(1.0, 1.1, 2.0, -0.2)


def test_gain_is_cached_per_profile():
    bangbang._cached_gain.cache_clear()
    for v in (0.1, 0.2, 0.3):
        bangbang.capture_position(1.0, 1.07, 3.3, v)
    info = bangbang._cached_gain.cache_info()
    assert info.misses == 1 and info.hits == 2
    # the cached gain is x_cp/ẋ0 of the thesis's integration + bisection, and another
    # profile gets its own (a key that dropped an argument would reuse this one)
    assert bangbang.capture_gain(1.0, 1.07, 3.3) == pytest.approx(
        bangbang.capture_position_search(1.0, 1.07, 3.3, 1.0), rel=1e-4)
    assert bangbang.capture_gain(1.0, 1.07, 6.6) == pytest.approx(
        bangbang.capture_position_search(1.0, 1.07, 6.6, 1.0), rel=1e-4)
    assert bangbang.capture_position(1.0, 1.07, 3.3, 0.3) == pytest.approx(
        bangbang.capture_position_search(1.0, 1.07, 3.3, 0.3), rel=1e-4)
