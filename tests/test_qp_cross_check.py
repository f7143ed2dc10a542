"""proxsuite's whole-body QP answer, cross-checked through qpsolvers with another backend.

The problem is captured from a real controller tick (Valkyrie-scale standing, a push-like
momentum-rate demand), exported with :func:`vhip_wbc.control.qp_export.export_qp`, then
solved again by an active-set solver (daqp or quadprog, from ``vhip_wbc[qp]``).
"""

from __future__ import annotations

import numpy as np
import pytest

qpsolvers = pytest.importorskip("qpsolvers")
OTHERS = [s for s in ("daqp", "quadprog", "clarabel", "osqp") if s in qpsolvers.available_solvers]


@pytest.fixture(scope="module")
def captured(tmp_path_factory):
    from vhip_wbc.control.qp_export import QpProblem, standing_problem

    # a hard push-like ldot (N): some contact-force weights end on their lower bound
    problem, x = standing_problem("valkyrie_scale", (400.0, 300.0, 0.0))
    path = tmp_path_factory.mktemp("qp") / "tick.npz"
    problem.save(str(path))  # the capture round-trips through a file
    return QpProblem.load(str(path)), x


def test_export_is_the_problem_proxsuite_solved(captured):
    problem, x = captured
    assert problem.H.shape == (problem.n, problem.n) and problem.A.shape[0] == 6
    assert problem.violation(x) < 1e-5
    active = np.isclose(x, problem.l_box, atol=1e-6) | np.isclose(x, problem.u_box, atol=1e-6)
    assert active.sum() > 0  # the inequalities matter in this problem
    # x is optimal for the exported problem: the KKT stationarity holds up to the active box
    grad = problem.H @ x + problem.g
    lam, *_ = np.linalg.lstsq(problem.A.T, -grad, rcond=None)
    resid = grad + problem.A.T @ lam
    free = (x > problem.l_box + 1e-6) & (x < problem.u_box - 1e-6)
    assert np.abs(resid[free]).max() < 1e-3 * max(1.0, np.abs(grad).max())


@pytest.mark.skipif(not OTHERS, reason="no second qpsolvers backend (pip install 'vhip_wbc[qp]')")
@pytest.mark.parametrize("solver", OTHERS)
def test_proxsuite_matches_another_backend(captured, solver):
    from vhip_wbc.control.qp_export import cross_check

    problem, x = captured
    check = cross_check(problem, x, solver)
    assert check.violation_other < 1e-6
    assert abs(check.objective_gap) < 1e-4, check
    assert check.max_abs_dx < 1e-2, check


def test_unknown_backend_is_a_clear_error(captured):
    from vhip_wbc.control.qp_export import solve_qpsolvers

    with pytest.raises(ValueError, match="not installed"):
        solve_qpsolvers(captured[0], "no_such_solver")
