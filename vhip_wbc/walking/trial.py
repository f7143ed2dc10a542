"""One walking trial (``motion: walking``): the walking controller in the MuJoCo loop.

Reuses the standing trial's pieces (:class:`vhip_wbc.trial.TrialResult`, its per-tick
recorder, the fall criteria), with walking's own definitions:

* **Foot slip** is measured for a foot in contact from where it touched down (the
  standing trial measures from the start).
* **Steps completed**: steps whose foot touched down and had settled by the start of the
  next single support (the last one: by the plan's end) before any fall.
* **Recovered** (thesis 6-3-1): unpushed, all steps completed without a fall; pushed in
  single support k, four more steps after the pushed one (k + 5 steps) without a fall.
  A pushed trial ends as soon as that is decided (the outcome cannot change afterwards).
* ``max_footstep_error_m``: the largest horizontal distance of a completed step's foot
  from its planned foothold.

Extra per-tick channels go to the MCAP log under ``/walking``: the walking phase and
step, the contact state, the reference CMP, r_cmp,d, and the vertical-motion law's
action, phase, φ, δ, φ_f, δ_f and z_max(t).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from vhip_wbc.scenario import Scenario
from vhip_wbc.sim.outcome import FallCriteria, check_fall, foot_tilt_rad
from vhip_wbc.sim.simulator import Simulator
from vhip_wbc.walking.controller import WalkingController
from vhip_wbc.walking.state_machine import WalkPhase

WALKING_FIELDS = (
    ("walk_phase", (), np.int64),
    ("step_index", (), np.int64),
    ("in_contact", (2,), np.int64),
    ("cmp_ref", (2,), float),
    ("cmp_desired", (2,), float),
    ("action", (), np.int64),
    ("height_phase", (), np.int64),
    ("phi", (), float),
    ("delta", (), float),
    ("phi_f", (), float),
    ("delta_f", (), float),
    ("z_max_now", (), float),
)


def run_walking_trial(
    scenario: Scenario, *, out_dir: Path | None = None, log: bool = False, log_name: str | None = None
) -> Any:
    """Simulate a ``motion: walking`` scenario; returns a :class:`vhip_wbc.trial.TrialResult`."""
    from vhip_wbc.trial import TrialResult, _Recorder, controller_tick, load_scenario_robot

    wall0 = time.perf_counter()
    assert scenario.walking is not None
    robot = load_scenario_robot(scenario)
    ctrl = WalkingController(
        robot, scenario.controller, scenario.walking, scenario.control_dt_s, source=scenario.source
    )
    sim = Simulator(robot, scenario.physics_dt_s, scenario.control_dt_s)
    qpos0, qvel0 = robot.standing_state()
    sim.reset(qpos0, qvel0)
    ctrl.reset(robot.q_pin(sim.data.qpos), robot.v_pin(sim.data.qpos, sim.data.qvel))
    crit = FallCriteria(pelvis_min_height_m=robot.description.pelvis_min_height_m)
    mass = robot.total_mass_kg
    push = scenario.push
    push_vec = np.zeros(3) if push is None else np.asarray(push.force_in_heading_frame(mass))
    needed_steps = scenario.walking.steps if push is None else (push.step or 0) + 5
    n_ticks = int(round(scenario.duration_s / scenario.control_dt_s))
    rec = _Recorder(n_ticks, robot)
    for name, shape, dtype in WALKING_FIELDS:
        setattr(rec, name, np.zeros((n_ticks, *shape), dtype=dtype))
    pelvis_body = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_BODY, robot.description.pelvis_body)
    reason: str | None = None
    com0 = None
    anchor = [None, None]  # where each foot in contact touched down
    max_slip = max_rot = momentum_err = 0.0
    for _k in range(n_ticks):
        d = sim.data
        t = float(d.time)
        out = controller_tick(ctrl, robot, d)
        if out is None:
            reason = "controller_failure"
            break
        sol = out.solution
        kin = out.kin
        if com0 is None:
            com0 = kin.com_m[:2].copy()
        slip = 0.0
        for i in (0, 1):
            if out.in_contact[i] and out.phase != WalkPhase.HOLD:
                if anchor[i] is None:
                    anchor[i] = kin.foot_pos_m[i, :2].copy()
                slip = max(slip, float(np.hypot(*(kin.foot_pos_m[i, :2] - anchor[i]))))
            else:
                anchor[i] = None
        max_slip = max(max_slip, slip)
        max_rot = max(max_rot, foot_tilt_rad(kin.foot_rot[0]), foot_tilt_rad(kin.foot_rot[1]))
        forces, points, body_contact, friction_ratio = sim.contacts()
        pushing = push is not None and push.start_s <= t < push.start_s + push.duration_s - 1e-9
        sim.push_force_world = push_vec if pushing else np.zeros(3)
        i = rec.record(
            t, d, sol, kin,
            icp_xy=out.icp_xy_m, icp_ref_xy=out.icp_ref_xy_m, icp_error=out.icp_error_m,
            cop_desired_xy=out.cop_desired_xy_m, cop_unclamped_xy=out.cmp_unclamped_xy_m,
            cop_saturated=out.cop_saturated, polygon=out.polygon, ldot_desired=out.ldot_desired_n,
            height=out.height, forces=forces, points=points, friction_ratio=friction_ratio,
            push_force=sim.push_force_world, push_point=sim.push_point_world(),
        )
        h = out.height
        rec.walk_phase[i] = int(out.phase)
        rec.step_index[i] = out.step_index
        rec.in_contact[i] = out.in_contact
        rec.cmp_ref[i] = out.cmp_ref_xy_m
        rec.cmp_desired[i] = out.cmp_desired_xy_m
        rec.action[i] = int(h.action)
        rec.height_phase[i] = int(h.phase)
        rec.phi[i], rec.delta[i] = h.phi_rad, h.delta_m
        rec.phi_f[i], rec.delta_f[i] = h.phi_f_rad, h.delta_f_m
        rec.z_max_now[i] = h.z_max_now_m
        if not pushing and not out.cop_saturated:
            la = sol.momentum_rate_achieved[:3]
            momentum_err = max(momentum_err, float(np.linalg.norm(la - out.ldot_desired_n) / (mass * 9.81)))
        reason = check_fall(crit, float(d.xpos[pelvis_body, 2]), body_contact, kin.foot_rot, slip)
        if reason is not None:
            break
        if push is not None and ctrl.steps_completed >= needed_steps:
            break  # four steps after the pushed one: the outcome is decided
        sim.step(sol.tau_nm)
    n = rec.n
    steps_done = ctrl.steps_completed
    recovered = reason is None and steps_done >= needed_steps
    if reason is None:
        reason = "recovered" if recovered else "not_settled"
    impulse = 0.0 if push is None else float(np.linalg.norm(push_vec)) * push.duration_s
    com = rec.trimmed("com")
    errors = ctrl.footstep_errors
    up = [t for t, a in ctrl.height_law.actions_fired]
    result: dict[str, Any] = dict(
        recovered=bool(recovered),
        reason=reason,
        controller=scenario.controller.type,
        robot=scenario.robot,
        direction_deg=None if push is None else push.direction_deg,
        normalized_impulse=impulse / mass,
        impulse_ns=impulse,
        push_force_n=float(np.linalg.norm(push_vec)),
        max_com_drift_m=float(np.max(np.hypot(*(com[:, :2] - com0).T))) if n else 0.0,
        max_foot_slip_m=max_slip,
        max_foot_rotation_deg=math.degrees(max_rot),
        min_polygon_margin_m=float(rec.trimmed("polygon_margin").min()) if n else 0.0,
        max_icp_error_m=float(rec.trimmed("icp_error").max()) if n else 0.0,
        max_com_height_m=float(com[:, 2].max()) if n else 0.0,
        min_com_height_m=float(com[:, 2].min()) if n else 0.0,
        bang_up_s=up[0] if up else None,
        bang_down_s=None,
        max_friction_ratio=float(rec.trimmed("friction_ratio").max()) if n else 0.0,
        min_rho=float(rec.trimmed("rho_min").min()) if n else 0.0,
        max_base_residual=float(rec.trimmed("base_residual").max()) if n else 0.0,
        max_momentum_error_rel=momentum_err,
        tau_clamped_ticks=int(np.count_nonzero(rec.trimmed("tau_clamped"))),
        qp_max_iterations=int(rec.trimmed("qp_iterations").max()) if n else 0,
        sim_s=float(sim.data.time),
        ticks=n,
        mcap=None,
        steps_completed=steps_done,
        max_footstep_error_m=max(errors) if errors else None,
    )
    if log:
        from vhip_wbc.recording.mcap_log import write_trial_log
        from vhip_wbc.recording.trial_log import recording_to_log, trial_log_path

        path = trial_log_path(out_dir, scenario, log_name)
        result["mcap"] = str(path)
        result["wall_s"] = time.perf_counter() - wall0
        tlog = recording_to_log(scenario, robot, rec, result)
        tlog.channels["/walking"] = {name: rec.trimmed(name) for name, _, _ in WALKING_FIELDS}
        write_trial_log(path, tlog)
    result["wall_s"] = time.perf_counter() - wall0
    return TrialResult(**result)
