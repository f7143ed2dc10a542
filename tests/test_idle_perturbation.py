"""A push that is over lets the simulator run a tick's physics steps in one MuJoCo call.

Oracle: the same trial with the push wrapped in a proxy that has no ``idle_from`` (the
contract's optional method), so that ``before_step``/``after_step`` are called around
every physics step to the end, as for any plug-in perturbation without it. Every recorded
array and every result field (wall time aside) must be the same doubles; and the fast
path must really have been taken in one run and not in the other. The window test of
``idle_from`` is checked against the push's own step count (thesis 5-2-1: a constant force
over ``[start_s, start_s + duration_s)``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from result_compare import same  # next to this file

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, simulate

SCENARIO = {"robot": "valkyrie_scale", "controller": {"type": "vertical_motion"}, "duration_s": 1.6,
            "push": {"direction_deg": 30.0, "normalized_impulse": 0.3, "duration_s": 0.1, "start_s": 0.3}}


class NoIdle:
    """The wrapped perturbation, every attribute but ``idle_from``."""

    def __init__(self, inner):
        self._inner = inner

    def __getattr__(self, name):
        if name == "idle_from":
            raise AttributeError(name)
        return getattr(self._inner, name)


def run(wrap: bool):
    trial = assemble(parse_scenario(SCENARIO, source="<test>"))
    if wrap:
        trial.perturbations = tuple(NoIdle(p) for p in trial.perturbations)
        trial.sim.perturbations = trial.perturbations
    calls = []
    before = trial.perturbations[0].before_step

    def counting(model, data):
        calls.append(float(data.time))
        before(model, data)

    target = trial.perturbations[0]._inner if wrap else trial.perturbations[0]
    target.before_step = counting
    out = simulate(trial)
    return out, calls, trial.sim


def test_idle_push_steps_alike():
    fast, fast_calls, fast_sim = run(wrap=False)
    slow, slow_calls, slow_sim = run(wrap=True)
    # the fast path was taken after the push (and only then), the slow one never
    assert fast_sim._idle is True
    assert slow_sim._idle is False
    n_ticks = fast.result["ticks"]
    assert len(slow_calls) == 2 * n_ticks  # every physics step of the trial
    # fast: physics steps 0-401, i.e. up to the control tick at 0.400 s, whose first step
    # (the first after the window [0.3, 0.4) s) clears the force; from the next tick on, idle
    assert len(fast_calls) == 402
    assert math.isclose(max(fast_calls), 0.401, abs_tol=1e-9)
    ra, rb = fast.recorder, slow.recorder
    assert ra.n == rb.n
    for name in ("t", "qpos", "qvel", "tau_applied", "com", "com_vel", "icp", "mj_forces", "contact_points",
                 "push_force", "push_point", "polygon_margin", "cop_measured"):
        np.testing.assert_array_equal(ra.trimmed(name), rb.trimmed(name), err_msg=name)
    assert ra.signals.keys() == rb.signals.keys()
    for name in ra.signals:
        if name != "qp/solve_time":  # the QP's wall clock
            np.testing.assert_array_equal(ra.trimmed(name), rb.trimmed(name), err_msg=name)
    strip = ("wall_s",)
    assert same({k: v for k, v in fast.result.items() if k not in strip},
                {k: v for k, v in slow.result.items() if k not in strip})


@pytest.mark.parametrize("t_s,applied,idle", [
    (0.299, False, False),  # before the window
    (0.300, True, False),  # its first step
    (0.399, True, False),  # its last step
    (0.400, True, False),  # after it, the force not yet cleared
    (0.400, False, True),  # cleared: idle for good
    (1.500, False, True),
])
def test_idle_from_window(t_s, applied, idle):
    trial = assemble(parse_scenario(SCENARIO, source="<test>"))
    push = trial.perturbations[0]
    push._applied = applied
    assert push.idle_from(t_s) is idle
