"""Benchmark of the 500 Hz control tick and of the closed loop (``vhip-wbc bench``).

Two measurements on the same scenario (an unpushed stand, or a push if given):

* the per-tick breakdown — state conversion (MuJoCo → Pinocchio), Pinocchio
  (kinematics, Jacobians, A and Ȧq̇), ICP + height law, QP build, QP solve, inverse
  dynamics, MuJoCo steps and contact read-out — as medians and p99 over all ticks of an
  instrumented run;
* the closed-loop real-time factor of the real trial loop (``run_trial``, no log),
  sim time / wall time, median over ``repeats`` runs.
"""

from __future__ import annotations

import time

import numpy as np

from vhip_wbc.control.standing import StandingController
from vhip_wbc.robot.model import load_robot
from vhip_wbc.scenario import Scenario, parse_scenario
from vhip_wbc.sim.simulator import Simulator
from vhip_wbc.trial import run_trial

PHASES = ("state", "pinocchio", "icp_height", "qp_build", "qp_solve", "inverse_dynamics", "mj_step",
          "contacts")


def bench_scenario(robot: str, duration_s: float = 4.0, controller: str = "default") -> Scenario:
    return parse_scenario(
        {"robot": robot, "motion": "standing", "controller": {"type": controller},
         "duration_s": duration_s},
        source="<bench>",
    )


def tick_breakdown(scenario: Scenario) -> dict[str, np.ndarray]:
    """Per-tick wall times (s) of each phase of the control loop."""
    robot = load_robot(scenario.robot)
    ctrl = StandingController(robot, scenario.controller, scenario.control_dt_s)
    sim = Simulator(robot, scenario.physics_dt_s, scenario.control_dt_s)
    sim.reset(*robot.standing_state())
    d = sim.data
    ctrl.reset(robot.q_pin(d.qpos), robot.v_pin(d.qpos, d.qvel))
    n = int(round(scenario.duration_s / scenario.control_dt_s))
    out = {k: np.zeros(n) for k in (*PHASES, "tick")}
    clock = time.perf_counter
    for k in range(n):
        t0 = clock()
        q = robot.q_pin(d.qpos)
        v = robot.v_pin(d.qpos, d.qvel)
        t1 = clock()
        res = ctrl.tick(float(d.time), q, v, measure=True)
        t2 = clock()
        sim.step(res.tau_nm)
        t3 = clock()
        sim.contacts()
        t4 = clock()
        out["state"][k] = t1 - t0
        for name, value in res.solution.timings_s.items():
            out[name][k] = value
        out["mj_step"][k] = t3 - t2
        out["contacts"][k] = t4 - t3
        out["tick"][k] = t2 - t0  # the controller's tick: state conversion to torques
    return out


def run_benchmark(robot: str = "valkyrie_scale", duration_s: float = 4.0, repeats: int = 3) -> dict:
    scenario = bench_scenario(robot, duration_s)
    run_trial(scenario)  # warm-up: imports, model build, caches
    br = tick_breakdown(scenario)
    rtf = []
    walls = []
    for _ in range(repeats):
        r = run_trial(scenario)
        walls.append(r.wall_s)
        rtf.append(r.sim_s / r.wall_s)
    ms = 1e3
    return {
        "robot": robot,
        "sim_s": duration_s,
        "ticks": int(len(br["tick"])),
        "tick_median_ms": float(np.median(br["tick"]) * ms),
        "tick_p99_ms": float(np.percentile(br["tick"], 99) * ms),
        "loop_median_ms": float(np.median(br["tick"] + br["mj_step"] + br["contacts"]) * ms),
        "breakdown_ms": {
            k: {"median": float(np.median(br[k]) * ms), "p99": float(np.percentile(br[k], 99) * ms)}
            for k in PHASES
        },
        "realtime_factor": float(np.median(rtf)),
        "trial_wall_s_median": float(np.median(walls)),
        "repeats": repeats,
    }
