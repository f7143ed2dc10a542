"""The floors under the tick: what the three libraries' own calls cost, with no glue.

    python experiments/speed/floors.py [--robot valkyrie_scale] [--impulse 0.35] [--json]

1. proxsuite: every QP of a pushed trial (the default controller, push from behind at
   ``--impulse``) is captured at the controller's ``update``/``solve`` and re-solved in a
   fresh ``dense.QP`` with the controller's settings, warm-started in the same sequence;
   update and solve timed separately (medians) and the solution checked against the
   controller's (max |Δx|).
2. MuJoCo: ``mj_step`` of the standing robot in a tight loop (median of 5 blocks of 1000)
   and MuJoCo's own per-stage timers.
3. Pinocchio: the controller's kinematics calls (forwardKinematics with q̈ = 0, frame
   placements, joint Jacobians, centroidal map and its time variation, RNEA) in a tight loop.

Sum = update + solve + 2 × mj_step (physics at 1 kHz, control at 500 Hz) + Pinocchio: the
cost of a tick with zero Python, and the real-time factor it allows (2 ms / sum). Tight
loops keep the caches warm, so these are lower bounds of what the same calls cost inside
the loop.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np
import pinocchio as pin
import proxsuite

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, load_scenario_mapping, simulate


def _per_call_us(f, n: int = 2000, blocks: int = 5) -> float:
    for _ in range(200):
        f()
    out = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        out.append((time.perf_counter() - t0) / n * 1e6)
    return float(np.median(out))


class _Capture:
    """Stands in for the controller's proxsuite QP and records what it is given."""

    def __init__(self, qp):
        self._qp, self.calls = qp, []

    def __getattr__(self, name):
        return getattr(self._qp, name)

    def init(self, *a):
        self.calls.append(tuple(None if x is None else np.array(x) for x in a))
        return self._qp.init(*a)

    def update(self, *a):
        self.calls.append(tuple(None if x is None else np.array(x) for x in a))
        return self._qp.update(*a)

    def solve(self):
        out = self._qp.solve()
        self.calls[-1] = (*self.calls[-1], self._qp.results.x.copy())
        return out


def proxsuite_floor(robot: str, impulse: float) -> dict:
    mapping = load_scenario_mapping("scenarios/valkyrie_rear_default.yaml",
                                    [f"robot={robot}", f"push.normalized_impulse={impulse}", "duration_s=2.5"])
    trial = assemble(parse_scenario(mapping, source="<floors>"))
    wbc = trial.controller.wbc
    cap = _Capture(wbc.qp)
    wbc.qp = cap
    simulate(trial)
    s0 = wbc.qp._qp.settings
    qp = proxsuite.proxqp.dense.QP(wbc.n, 6, wbc.n_in, True)
    for k in ("eps_abs", "eps_rel", "max_iter", "verbose", "initial_guess"):
        setattr(qp.settings, k, getattr(s0, k))
    t_upd, t_sol, dx, iters = [], [], [], []
    for k, call in enumerate(cap.calls):
        args, x_ctrl = call[:9], call[9]
        t0 = time.perf_counter()
        (qp.init if k == 0 else qp.update)(*args)
        t1 = time.perf_counter()
        qp.solve()
        t2 = time.perf_counter()
        t_upd.append(t1 - t0)
        t_sol.append(t2 - t1)
        iters.append(qp.results.info.iter)
        dx.append(float(np.abs(qp.results.x - x_ctrl).max()))
    return {"qps": len(cap.calls), "n": wbc.n, "update_us": float(np.median(t_upd[1:]) * 1e6),
            "solve_us": float(np.median(t_sol[1:]) * 1e6), "iterations_median": float(np.median(iters)),
            "max_abs_dx_vs_controller": max(dx)}


def mujoco_floor(robot: str) -> dict:
    mapping = load_scenario_mapping("scenarios/valkyrie_stand.yaml", [f"robot={robot}", "duration_s=0.5"])
    trial = assemble(parse_scenario(mapping, source="<floors>"))
    simulate(trial)
    m, d = trial.sim.model, trial.sim.data
    step = _per_call_us(lambda: mujoco.mj_step(m, d))
    for t in d.timer:
        t.duration, t.number = 0.0, 0
    n = 2000
    for _ in range(n):
        mujoco.mj_step(m, d)
    stages = {mujoco.mjtTimer(i).name.removeprefix("mjTIMER_").lower(): d.timer[i].duration / n * 1e6
              for i in range(len(d.timer)) if d.timer[i].number}
    return {"mj_step_us": step, "ncon": int(d.ncon), "nefc": int(d.nefc), "stages_us": stages}


def pinocchio_floor(robot: str) -> dict:
    mapping = load_scenario_mapping("scenarios/valkyrie_stand.yaml", [f"robot={robot}", "duration_s=0.1"])
    trial = assemble(parse_scenario(mapping, source="<floors>"))
    model = trial.robot.pin_model
    data = model.createData()
    q = trial.state.q.copy()
    v = np.random.default_rng(0).normal(scale=0.1, size=model.nv)
    zero = np.zeros(model.nv)
    calls = {
        "forwardKinematics": lambda: pin.forwardKinematics(model, data, q, v, zero),
        "updateFramePlacements": lambda: pin.updateFramePlacements(model, data),
        "computeJointJacobians": lambda: pin.computeJointJacobians(model, data),
        "computeCentroidalMapTimeVariation": lambda: pin.computeCentroidalMapTimeVariation(model, data, q, v),
        "rnea": lambda: pin.rnea(model, data, q, v, zero),
    }
    out = {k: _per_call_us(f) for k, f in calls.items()}
    out["total_us"] = sum(out.values())
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="valkyrie_scale")
    ap.add_argument("--impulse", type=float, default=0.35)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = {"robot": args.robot, "proxsuite": proxsuite_floor(args.robot, args.impulse),
           "mujoco": mujoco_floor(args.robot), "pinocchio": pinocchio_floor(args.robot)}
    floor = (res["proxsuite"]["update_us"] + res["proxsuite"]["solve_us"] + 2 * res["mujoco"]["mj_step_us"]
             + res["pinocchio"]["total_us"])
    res["floor_us_per_tick"] = floor
    res["max_realtime_factor"] = 2000.0 / floor
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    p, mj, pn = res["proxsuite"], res["mujoco"], res["pinocchio"]
    print(f"proxsuite ({p['qps']} QPs, n = {p['n']}): update {p['update_us']:.1f} µs, solve {p['solve_us']:.1f} µs "
          f"(median {p['iterations_median']:.0f} iterations; "
          f"max |Δx| vs the controller {p['max_abs_dx_vs_controller']:.1e})")
    print(f"mj_step: {mj['mj_step_us']:.1f} µs ({mj['ncon']} contacts, {mj['nefc']} constraint rows); stages "
          + ", ".join(f"{k} {v:.1f}" for k, v in mj["stages_us"].items() if k in ("position", "velocity",
                                                                                  "constraint", "advance")))
    print("pinocchio: " + ", ".join(f"{k} {v:.1f}" for k, v in pn.items() if k != "total_us")
          + f"; total {pn['total_us']:.1f} µs")
    print(f"floor per 2 ms tick (no Python): {floor:.0f} µs -> at most {res['max_realtime_factor']:.1f}x real time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
