"""The compiled kernels of the tick against the numpy expressions they replace.

Bit-identity with numpy (OpenBLAS's fused multiply-add chains) is a property of this machine's
BLAS and is checked by experiments/speed/compare_torques.py; here the kernels must agree with
the numpy expressions to rounding, and the table-passing variants with the plain kernels exactly.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from vhip_wbc.bench import bench_scenario
from vhip_wbc.control import kernels
from vhip_wbc.recording.recorder import Recorder
from vhip_wbc.trial import assemble, simulate


@pytest.fixture(scope="module")
def stood() -> object:
    trial = assemble(bench_scenario("valkyrie_scale", 0.1))
    simulate(trial)
    return trial


def test_qp_cost_matches_numpy(stood) -> None:
    """H = (W J)ᵀ J + diag(reg) by structure equals the dense product; the q̈-ρ blocks are 0."""
    wbc = stood.controller.wbc
    wbc.update_kinematics(stood.state.q, stood.state.v)
    qdd_prev, rho_prev = wbc.qdd_prev.copy(), wbc.rho_prev.copy()  # the solve replaces them
    wbc.solve(np.array([10.0, -5.0, 2.0]))
    J, Jw, nv = wbc.J, wbc._Jw, wbc.nv
    np.testing.assert_array_equal(Jw, J * wbc.w[:, None])
    dense = Jw.T @ J + np.diag(wbc.reg)
    np.testing.assert_allclose(wbc._H, dense, rtol=1e-13, atol=1e-13 * np.abs(dense).max())
    assert not wbc._H[:nv, nv:].any() and not wbc._H[nv:, :nv].any()
    g = -(Jw.T @ wbc.b)
    g[:nv] -= wbc.jerk_w * qdd_prev
    g[nv:] -= wbc.rho_rate_w * rho_prev
    np.testing.assert_allclose(wbc._g, g, rtol=1e-12, atol=1e-12 * np.abs(g).max())


def test_frame_supports_are_the_nonzero_columns(stood) -> None:
    """The QP build skips H's terms outside each frame's supporting joints: they are exact
    zeros of the frame Jacobian, and the supports are proper subsets (the skip is in use)."""
    wbc = stood.controller.wbc
    frames = (wbc.robot.pelvis_frame, wbc.robot.chest_frame, *wbc.feet)
    wbc.update_kinematics(stood.state.q, stood.state.v)
    for k, fid in enumerate(frames):
        cols = wbc._support[k, 1 : 1 + wbc._support[k, 0]]
        assert 6 <= len(cols) < wbc.nv
        jac = pin.getFrameJacobian(wbc.model, wbc.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert not np.delete(jac, cols, axis=1).any()


def test_feet_from_placements(stood) -> None:
    wbc = stood.controller.wbc
    kin = wbc.update_kinematics(stood.state.q, stood.state.v)
    for i, fid in enumerate(wbc.feet):
        m = wbc.data.oMf[fid]
        np.testing.assert_array_equal(kin.foot_pos_m[i], m.translation)
        np.testing.assert_array_equal(kin.foot_rot[i], m.rotation)
        expect = m.translation + wbc.contact_in_foot[i] @ m.rotation.T
        np.testing.assert_allclose(kin.contact_points_m[wbc.point_slices[i]], expect, rtol=0, atol=1e-15)


def test_rotation_error_inputs() -> None:
    rng = np.random.default_rng(0)
    rots = [pin.exp3(rng.standard_normal(3)) for _ in range(8)]
    out = np.zeros((4, 3, 3))
    kernels.rotation_error_inputs(rots[0], rots[1], rots[2], rots[3], rots[4], rots[5], np.stack(rots[6:]), out)
    for k, (a, r) in enumerate(((rots[0], rots[1]), (rots[2], rots[3]), (rots[4], rots[6]), (rots[5], rots[7]))):
        np.testing.assert_allclose(out[k], a @ r.T, rtol=0, atol=1e-15)


def test_harness_row_table_equals_harness_row() -> None:
    rng = np.random.default_rng(1)
    n, nq, nv, nj, p = 4, 9, 8, 2, 8
    qpos, qvel, tau = rng.standard_normal(nq), rng.standard_normal(nv), rng.standard_normal(nj)
    com, vcom = np.array([0.01, 0.02, 1.0]), rng.standard_normal(3)
    foot_rot = np.stack([pin.exp3(0.1 * rng.standard_normal(3)) for _ in range(2)])
    pts, cpoints = rng.standard_normal((p, 3)), rng.standard_normal((p, 3))
    forces = np.abs(rng.standard_normal((p, 3))) * 100.0
    starts, stops = np.array([0, 4]), np.array([4, 8])

    def channels() -> list[np.ndarray]:
        z = np.zeros
        return [z(n), z((n, nq)), z((n, nv)), z((n, nj)), z((n, 3)), z((n, 3)), z((n, 2)), z((n, p + 1, 2)),
                z(n, dtype=np.int64), z(n), z((n, 2)), z(n), z(n, dtype=np.int64), z((n, p, 3)), z((n, p, 3)), z(n),
                z((n, 2), dtype=np.int64), z(n)]

    a, b = channels(), channels()
    r1 = kernels.harness_row(2, 0.5, qpos, qvel, tau, com, vcom, 9.81, foot_rot, pts, forces, cpoints, starts, stops,
                             150.0, 1, 0.3, *a)
    table = kernels.ArrayTable([qpos, qvel, com, vcom, foot_rot, pts, forces, cpoints, starts, stops, *b])
    r2 = kernels.harness_row_table(2, 0.5, tau, 1, 0.3, 9.81, 150.0, table.table)
    assert r1 == r2
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_array_table_rejects_non_contiguous() -> None:
    with pytest.raises(ValueError):
        kernels.ArrayTable([np.zeros((3, 3))[:, :2]])
    with pytest.raises(ValueError):
        kernels.ArrayTable([np.zeros(3, dtype=np.float32)])


def test_record_signals_same_and_changing_names() -> None:
    rec = Recorder(4, 1, 1, 1, 1, 1)
    rec.record_signals(0, {"a": 1.0, "b": np.array([1.0, 2.0])})
    rec.n = 1
    rec.record_signals(1, {"a": 2.0, "b": np.array([3.0, 4.0])})  # the same names: positional
    rec.n = 2
    rec.record_signals(2, {"b": np.array([5.0, 6.0]), "a": 3.0})  # other order
    rec.n = 3
    rec.record_signals(3, {"a": 4.0})  # "b" missing: NaN
    rec.n = 4
    np.testing.assert_array_equal(rec.signal("a"), [1.0, 2.0, 3.0, 4.0])
    b = rec.signal("b")
    np.testing.assert_array_equal(b[:3], [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    assert np.isnan(b[3]).all()


@pytest.mark.parametrize("robot", ["valkyrie_scale", "atlas_scale"])
def test_frame_readout_equals_binding(robot: str) -> None:
    """The QP build's frame read-outs from the Data's memory (frame Jacobians, classical
    accelerations, R_d Rᵀ) against Pinocchio's binding at random states: to rounding always,
    bit for bit where the controller's construction check chose them (this installation)."""
    trial = assemble(bench_scenario(robot, 0.01))
    wbc = trial.controller.wbc
    model, data = wbc.model, wbc.data
    exact = wbc._readout_matches_binding()
    jac, acc, rr = np.zeros((4, 6, wbc.nv)), np.zeros((4, 6)), np.zeros((4, 3, 3))
    table = wbc._frame_table_of(data, jac, acc, rr)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = pin.integrate(model, pin.neutral(model), rng.normal(size=model.nv))
        v = rng.normal(size=model.nv)
        wbc.update_kinematics(q, v)
        refs = [pin.exp3(rng.normal(size=3)) for _ in range(4)]
        kernels.frame_readout_table(table.table, *refs)
        rots = [data.oMf[f].rotation for f in wbc._frame_ids]
        for k, fid in enumerate(wbc._frame_ids):
            j_ref = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            a_ref = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
            r_ref = refs[k] @ rots[k].T
            np.testing.assert_allclose(jac[k], j_ref, rtol=0, atol=1e-12)
            np.testing.assert_allclose(acc[k], a_ref, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(rr[k], r_ref, rtol=0, atol=1e-15)
            if exact:
                np.testing.assert_array_equal(jac[k], j_ref)
                np.testing.assert_array_equal(acc[k], a_ref)


def test_observer_table_equals_binding(stood) -> None:
    """The observer's CoM, CoM velocity and feet read in place equal the binding's values."""
    from vhip_wbc.sim.observer import Observer

    obs = Observer(stood.robot)
    rng = np.random.default_rng(4)
    model, data = obs.model, obs.data
    for _ in range(5):
        q = pin.integrate(model, pin.neutral(model), rng.normal(size=model.nv))
        v = rng.normal(size=model.nv)
        obs.update(q, v)
        np.testing.assert_array_equal(obs.com_m, data.com[0])
        np.testing.assert_array_equal(obs.com_vel_mps, data.vcom[0])
        for i, fid in enumerate(obs.feet):
            m = data.oMf[fid]
            np.testing.assert_array_equal(obs.foot_pos_m[i], m.translation)
            np.testing.assert_array_equal(obs.foot_rot[i], m.rotation)
            expect = m.translation + obs.offsets[i] @ m.rotation.T
            np.testing.assert_allclose(obs.contact_points_m[obs.slices[i]], expect, rtol=0, atol=1e-15)


def test_python_hypot_is_pythons() -> None:
    """The compiled foot slip uses Python's math.hypot (correctly rounded), not libm's."""
    import math

    rng = np.random.default_rng(5)
    xs = rng.normal(size=20000) * 10.0 ** rng.uniform(-8, 0, size=20000)
    ys = np.where(rng.random(20000) < 0.3, xs * rng.uniform(0.999, 1.001, 20000),
                  rng.normal(size=20000) * 10.0 ** rng.uniform(-8, 0, size=20000))
    special = [(0.0, 0.0), (0.0, -3.0), (3.0, 4.0), (1e-310, 2e-310), (math.inf, math.nan), (math.nan, 1.0)]
    for x, y in [*zip(xs.tolist(), ys.tolist(), strict=True), *special]:
        got, want = kernels.python_hypot(x, y), math.hypot(x, y)
        assert got == want or (math.isnan(got) and math.isnan(want)), (x, y)


def test_fall_checks_table() -> None:
    """Slip from the anchors (standing: the first position; walking: re-anchored when loaded
    again), the fall codes in fall_reason's order, the at-rest test."""
    import math

    feet = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]])
    anchor, has = np.zeros((2, 2)), np.zeros(2, dtype=np.int64)
    loaded, slip = np.ones((4, 2), dtype=np.int64), np.zeros(4)
    xpos = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    com, vcom = np.array([0.0, 0.0, 1.0]), np.array([0.001, 0.0, 0.0])
    bounds = np.array([0.5, math.radians(15.0), 0.05, 0.01, 0.03, 0.005, 1.0])
    state = np.zeros(2)
    tab = kernels.ArrayTable([feet, anchor, has, loaded, slip, xpos, com, vcom, bounds, state])
    assert kernels.fall_checks_table(tab.table, 0, False, False, 0.01, 0.1, 1) == (0, True)
    feet[0, :2] += (0.03, 0.04)
    assert kernels.fall_checks_table(tab.table, 1, False, False, 0.02, 0.01, 1) == (0, False)
    assert slip[1] == math.hypot(0.03, 0.04) and state.tolist() == [slip[1], 0.02]
    feet[1, 0] += 0.06
    assert kernels.fall_checks_table(tab.table, 2, False, False, 0.0, 0.1, 1)[0] == 4  # foot_slipped
    assert kernels.fall_checks_table(tab.table, 2, False, False, 0.3, 0.1, 1)[0] == 3  # foot_tipped
    assert kernels.fall_checks_table(tab.table, 2, False, True, 0.3, 0.1, 1)[0] == 2  # body_contact
    xpos[1, 2] = 0.4
    assert kernels.fall_checks_table(tab.table, 2, False, True, 0.3, 0.1, 1)[0] == 1  # pelvis_low
    xpos[1, 2] = 1.0
    loaded[3] = (0, 1)  # walking: the left foot unloaded (no slip), the right re-anchored below
    has[1] = 0
    assert kernels.fall_checks_table(tab.table, 3, True, False, 0.0, 0.1, 1)[0] == 0
    assert has.tolist() == [0, 1] and slip[3] == 0.0
