"""In-process micro-timings of the control tick's pieces (µs, min of 7 batches), valkyrie_scale.

    PYTHONPATH=<checkout> python experiments/speed/micro_tick.py

After a 0.5 s stand, repeats at that one state: the controller's step, the WBC's Pinocchio pass,
its solve's three timed parts (QP build, proxsuite update + solve, inverse dynamics), the
harness's observer and the recorder's signal writes. Interleave two checkouts (A B A B) for a
ratio; the machine's load moves every figure.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable

import numpy as np

from vhip_wbc.bench import bench_scenario
from vhip_wbc.contract import RobotState
from vhip_wbc.sim.observer import Observer
from vhip_wbc.trial import assemble, simulate


def main() -> None:
    trial = assemble(bench_scenario("valkyrie_scale", 0.5))
    run = simulate(trial)
    ctrl, rec = trial.controller, run.recorder
    wbc = ctrl.wbc
    q, v = trial.state.q.copy(), trial.state.v.copy()
    state = RobotState(q, v, trial.state.nominal_q, trial.state.nominal_com_height_m)
    res: dict[str, float] = {}

    def timed(name: str, f: Callable[[], object], n: int = 2000) -> None:
        f()
        best = 1e9
        for _ in range(7):
            t0 = time.perf_counter()
            for _ in range(n):
                f()
            best = min(best, (time.perf_counter() - t0) / n)
        res[name] = best * 1e6

    timed("controller.step", lambda: ctrl.step(0.6, state), 500)
    timed("update_kinematics", lambda: wbc.update_kinematics(q, v))
    parts = collections.defaultdict(list)
    for _ in range(2000):
        sol = wbc.solve(np.zeros(3), measure=True)
        for k, x in sol.timings_s.items():
            parts[k].append(x)
    for k, x in parts.items():
        res["solve: " + k] = float(np.min(x)) * 1e6
    obs = Observer(trial.robot)
    timed("Observer.update", lambda: obs.update(q, v))
    out = ctrl.step(0.6, state)
    timed("record_signals", lambda: rec.record_signals(5, out.signals))
    print(" | ".join(f"{k} {x:.1f}" for k, x in res.items()))


if __name__ == "__main__":
    main()
