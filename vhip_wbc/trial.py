"""One push trial: scenario in, :class:`TrialResult` (and optionally an MCAP log) out.

The loop, per 2 ms control tick: read MuJoCo's state (perfect state estimation), convert
it to Pinocchio's convention, run the standing controller, check the fall criteria,
record the tick into preallocated arrays, hold the torques over the physics steps.
A QP failure or a non-finite value ends the trial as ``controller_failure`` with the last
good torques held; NaN never reaches MuJoCo.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from vhip_wbc.control.height import HeightCommand, HeightPhase
from vhip_wbc.control.standing import StandingController
from vhip_wbc.control.support_polygon import SupportPolygon
from vhip_wbc.control.wbc import Kinematics, WbcSolution
from vhip_wbc.exceptions import ControllerFailure, RobotError, ScenarioError
from vhip_wbc.robot.description import load_description
from vhip_wbc.robot.model import RobotModel, load_robot
from vhip_wbc.scenario import Scenario, apply_overrides, parse_scenario, read_scenario_mapping
from vhip_wbc.sim.outcome import FallCriteria, check_fall, foot_tilt_rad
from vhip_wbc.sim.simulator import Simulator, measured_cop

#: Early stop of a standing trial (``sim.early_stop``, default on): once the push is over
#: by EARLY_STOP_AFTER_PUSH_S, the height law is idle (re-armed), the CoM speed is below
#: EARLY_STOP_SPEED_MPS, the ICP is EARLY_STOP_MARGIN_M inside the polygon and the CoM is
#: within EARLY_STOP_HEIGHT_M of z0 — all of it without a break for EARLY_STOP_HOLD_S —
#: the trial ends as recovered. These bounds are 5x stricter than the end-of-trial test
#: (speed < 0.05 m/s, ICP inside); experiments/bench_early_stop.py checks that searches
#: give the same answers with and without it.
NO_PUSH = np.zeros(3)
NO_PUSH.setflags(write=False)  # shared by every tick without a push: never written
EARLY_STOP_AFTER_PUSH_S = 0.5
EARLY_STOP_SPEED_MPS = 0.01
EARLY_STOP_MARGIN_M = 0.03
EARLY_STOP_HEIGHT_M = 0.005
EARLY_STOP_HOLD_S = 0.25


@dataclass(frozen=True)
class TrialResult:
    """Outcome and summary of one trial (the JSON of ``vhip-wbc trial --json``).

    ``min_polygon_margin_m`` is the smallest signed distance of the ICP to the support
    polygon's boundary (positive inside); ``max_com_drift_m`` the largest horizontal CoM
    distance from its start; ``max_foot_slip_m`` the largest horizontal foot displacement.
    """

    recovered: bool
    reason: str
    controller: str
    robot: str
    direction_deg: float | None
    normalized_impulse: float
    impulse_ns: float
    push_force_n: float
    max_com_drift_m: float
    max_foot_slip_m: float
    max_foot_rotation_deg: float
    min_polygon_margin_m: float
    max_icp_error_m: float
    max_com_height_m: float
    min_com_height_m: float
    bang_up_s: float | None
    bang_down_s: float | None
    max_friction_ratio: float
    min_rho: float
    max_base_residual: float
    max_momentum_error_rel: float
    tau_clamped_ticks: int
    qp_max_iterations: int
    sim_s: float
    wall_s: float
    ticks: int
    mcap: str | None
    energy_j: float = 0.0  # mechanical work of the actuators, ∫ Σ_i |τ_i q̇_i| dt (J)
    peak_torque_nm: dict[str, float] | None = None  # per joint, max |τ applied| (N m)
    steps_completed: int | None = None  # walking only
    max_footstep_error_m: float | None = None  # walking only
    contact_duration_s: float | None = None  # ball push: time with a ball-plate force (s)
    nominal_impulse_ns: float | None = None  # ball push: m_ball √(2 g δz_ball), Eq. (5-12)
    initial_com_velocity_mps: list[float] | None = None  # initial: the solved CoM velocity
    z0_m: float | None = None  # the controller's nominal CoM height (m)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Recorder:
    """Preallocated per-tick arrays (one row per control tick)."""

    def __init__(self, n: int, robot: RobotModel):
        m = robot.mj_model
        nj = robot.n_joints
        z = np.zeros
        self.n = 0
        self.t = z(n)
        self.qpos = z((n, m.nq))
        self.qvel = z((n, m.nv))
        self.tau_desired = z((n, nj))
        self.tau_applied = z((n, nj))
        self.com = z((n, 3))
        self.com_vel = z((n, 3))
        self.icp = z((n, 2))
        self.icp_ref = z((n, 2))
        self.icp_error = z(n)
        self.cop_desired = z((n, 2))
        self.cop_unclamped = z((n, 2))
        self.cop_measured = z((n, 2))
        self.cop_saturated = z(n, dtype=np.int64)
        self.polygon_margin = z(n)
        npts = robot.n_contact_points
        self.polygon = z((n, npts + 1, 2))  # support polygon per tick: ≤ P vertices, closed
        self.polygon_count = z(n, dtype=np.int64)
        self.ldot_desired = z((n, 3))
        self.hdot_achieved = z((n, 6))
        self.phase = z(n, dtype=np.int64)
        self.zdd_desired = z(n)
        self.z_ref = z(n)
        self.qp_status = z(n, dtype=np.int64)
        self.qp_iterations = z(n, dtype=np.int64)
        self.qp_solve_time = z(n)
        self.base_residual = z(n)
        self.tau_clamped = z(n, dtype=np.int64)
        self.rho_min = z(n)
        self.friction_ratio = z(n)
        self.qp_forces = z((n, npts, 3))
        self.mj_forces = z((n, npts, 3))
        self.contact_points = z((n, npts, 3))
        self.push_force = z((n, 3))
        self.push_point = z((n, 3))

    def record(
        self, t: float, data: mujoco.MjData, sol: WbcSolution, kin: Kinematics, *,
        icp_xy: np.ndarray, icp_ref_xy: np.ndarray, icp_error: float, cop_desired_xy: np.ndarray,
        cop_unclamped_xy: np.ndarray, cop_saturated: bool, polygon: SupportPolygon,
        ldot_desired: np.ndarray, height: HeightCommand, forces: np.ndarray, points: np.ndarray,
        friction_ratio: float, push_force: np.ndarray, push_point: np.ndarray,
    ) -> int:
        """Write one control tick into row ``n`` and return that row's index."""
        i = self.n
        self.t[i] = t
        self.qpos[i] = data.qpos[: self.qpos.shape[1]]  # a ball model has more joints
        self.qvel[i] = data.qvel[: self.qvel.shape[1]]
        self.tau_desired[i] = sol.tau_desired_nm
        self.tau_applied[i] = sol.tau_nm
        self.com[i] = kin.com_m
        self.com_vel[i] = kin.com_vel_mps
        self.icp[i] = icp_xy
        self.icp_ref[i] = icp_ref_xy
        self.icp_error[i] = icp_error
        self.cop_desired[i] = cop_desired_xy
        self.cop_unclamped[i] = cop_unclamped_xy
        self.cop_measured[i] = measured_cop(forces, points)
        self.cop_saturated[i] = cop_saturated
        self.polygon_margin[i] = polygon.signed_distance(icp_xy)
        v = polygon.vertices_xy
        k = len(v)
        self.polygon[i, :k] = v
        self.polygon[i, k:] = v[0]  # closed outline, padded with the first vertex
        self.polygon_count[i] = k
        self.ldot_desired[i] = ldot_desired
        self.hdot_achieved[i] = sol.momentum_rate_achieved
        self.phase[i] = int(height.phase)
        self.zdd_desired[i] = height.zdd_d
        self.z_ref[i] = height.z_ref_m
        self.qp_status[i] = sol.status
        self.qp_iterations[i] = sol.iterations
        self.qp_solve_time[i] = sol.solve_time_s
        self.base_residual[i] = sol.base_residual
        self.tau_clamped[i] = sol.tau_clamped
        self.rho_min[i] = sol.rho.min()
        self.friction_ratio[i] = friction_ratio
        self.qp_forces[i] = sol.contact_forces_n
        self.mj_forces[i] = forces
        self.contact_points[i] = kin.contact_points_m
        self.push_force[i] = push_force
        self.push_point[i] = push_point
        self.n = i + 1
        return i

    def trimmed(self, name: str) -> np.ndarray:
        return getattr(self, name)[: self.n]


def controller_tick(ctrl: Any, robot: RobotModel, data: mujoco.MjData) -> Any | None:
    """One control tick from MuJoCo's state (perfect state estimation), or None when the
    QP failed or produced non-finite torques: the trial then ends as controller_failure
    and the last good torques are the last ever sent (NaN never reaches MuJoCo)."""
    q = robot.q_pin(data.qpos)
    v = robot.v_pin(data.qpos, data.qvel)
    try:
        out = ctrl.tick(float(data.time), q, v)
    except (ControllerFailure, FloatingPointError, np.linalg.LinAlgError):
        return None
    sol = out.solution
    return out if sol.status == 0 and bool(np.all(np.isfinite(sol.tau_nm))) else None


def load_scenario_robot(scenario: Scenario) -> RobotModel:
    """The scenario's robot; an unknown or broken robot is reported against the scenario's
    ``robot`` field (RobotError's own message names the robot file and field)."""
    try:
        return load_robot(scenario.robot)
    except RobotError as exc:
        raise ScenarioError(str(exc), source=scenario.source, field="robot") from None


def run_trial(
    scenario: Scenario, *, out_dir: Path | None = None, log: bool = False, log_name: str | None = None
) -> TrialResult:
    """Simulate ``scenario``; with ``log`` write its MCAP into ``out_dir`` (default ``runs/``)."""
    if scenario.motion == "walking":
        from vhip_wbc.walking.trial import run_walking_trial

        return run_walking_trial(scenario, out_dir=out_dir, log=log, log_name=log_name)
    wall0 = time.perf_counter()
    robot = load_scenario_robot(scenario)
    qpos0, qvel0 = robot.standing_state()
    initial = None
    if scenario.initial is not None:  # issue 9: a solved whole-body initial state
        from vhip_wbc.sim.initial_state import solve_initial_state

        initial = solve_initial_state(robot, scenario.initial, scenario.source)
        qpos0, qvel0 = initial.qpos_mj, initial.qvel_mj
    z0 = robot.description.z0_m if initial is None else initial.com_height_m
    ctrl = StandingController(robot, scenario.controller, scenario.control_dt_s,
                              source=scenario.source, z0_m=z0)
    ball = None
    if scenario.push is not None and scenario.push.kind == "ball":
        from vhip_wbc.sim.ball import BallPush

        ball = BallPush(robot, scenario.push.ball, qpos0)
        sim = Simulator(robot, scenario.physics_dt_s, scenario.control_dt_s, model=ball.model,
                        geom_id=ball.geom_id, hooks=(ball,))
        sim.reset(*ball.full_state(qpos0, qvel0))
    else:
        sim = Simulator(robot, scenario.physics_dt_s, scenario.control_dt_s)
        sim.reset(qpos0, qvel0)
    q0 = robot.q_pin(sim.data.qpos)
    v0 = robot.v_pin(sim.data.qpos, sim.data.qvel)
    if initial is None:
        ctrl.reset(q0, v0)
    else:  # references from the nominal posture at z0, not from the disturbed state
        ctrl.reset(initial.q_nominal, np.zeros(robot.nv))
    crit = FallCriteria(pelvis_min_height_m=robot.description.pelvis_min_height_m)
    mass = robot.total_mass_kg
    push = scenario.push
    push_vec = np.zeros(3)
    if push is not None and ball is None:
        push_vec = np.asarray(push.force_in_heading_frame(mass))
    n_ticks = int(round(scenario.duration_s / scenario.control_dt_s))
    rec = _Recorder(n_ticks, robot)
    pelvis_body = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_BODY,
                                    robot.description.pelvis_body)
    feet0 = None
    com0 = None
    reason: str | None = None
    tau_hold = np.zeros(robot.n_joints)
    momentum_err = 0.0
    settled_since: float | None = None
    push_end = 0.0 if push is None else push.start_s + push.duration_s
    max_foot_rot = 0.0
    max_slip = 0.0
    for _ in range(n_ticks):
        d = sim.data
        t = float(d.time)
        out = controller_tick(ctrl, robot, d)
        if out is None:
            reason = "controller_failure"
            break
        sol = out.solution
        kin = out.kin
        if feet0 is None:
            feet0 = kin.foot_pos_m[:, :2].copy()
            com0 = kin.com_m[:2].copy()
        forces, points, body_contact, friction_ratio = sim.contacts()
        dxy = kin.foot_pos_m[:, :2] - feet0
        slip = math.sqrt(float((dxy * dxy).sum(axis=1).max()))
        max_slip = max(max_slip, slip)
        max_foot_rot = max(max_foot_rot, foot_tilt_rad(kin.foot_rot[0]), foot_tilt_rad(kin.foot_rot[1]))
        if ball is not None:
            pushing = bool(ball.force_world_n.any())
            push_end = math.inf if ball.contact_end_s is None else ball.contact_end_s
        else:
            pushing = push is not None and push.start_s <= t < push.start_s + push.duration_s - 1e-9
            sim.push_force_world = push_vec if pushing else NO_PUSH
        i = rec.record(
            t, d, sol, kin,
            icp_xy=out.icp.icp_xy_m, icp_ref_xy=out.icp.icp_ref_xy_m, icp_error=out.icp.icp_error_m,
            cop_desired_xy=out.icp.cop_desired_xy_m, cop_unclamped_xy=out.icp.cop_unclamped_xy_m,
            cop_saturated=out.icp.cop_saturated,
            polygon=out.polygon,
            ldot_desired=out.ldot_desired_n, height=out.height, forces=forces, points=points,
            friction_ratio=friction_ratio,
            push_force=sim.push_force_world if ball is None else ball.force_world_n,
            push_point=sim.push_point_world(),
        )
        ld = out.ldot_desired_n
        la = sol.momentum_rate_achieved[:3]
        if not pushing and not out.icp.cop_saturated:
            momentum_err = max(momentum_err, math.hypot(*(la - ld)) / (mass * 9.81))
        reason = check_fall(crit, float(d.xpos[pelvis_body, 2]), body_contact, kin.foot_rot, slip)
        if reason is not None:
            break
        if scenario.early_stop:
            at_rest = (
                push is not None
                and t >= push_end + EARLY_STOP_AFTER_PUSH_S
                and out.height.phase == HeightPhase.IDLE
                and float(np.linalg.norm(kin.com_vel_mps)) < EARLY_STOP_SPEED_MPS
                and rec.polygon_margin[i] > EARLY_STOP_MARGIN_M
                and abs(kin.com_m[2] - z0) < EARLY_STOP_HEIGHT_M
            )
            settled_since = (settled_since if settled_since is not None else t) if at_rest else None
            if settled_since is not None and t - settled_since >= EARLY_STOP_HOLD_S:
                break
        tau_hold = sol.tau_nm
        sim.step(tau_hold)
    sim_s = float(sim.data.time)
    n = rec.n
    recovered = False
    if reason is None:
        final_speed = float(np.linalg.norm(rec.com_vel[n - 1, :2])) if n else math.inf
        inside = n > 0 and rec.polygon_margin[n - 1] > 0.0
        recovered = inside and final_speed < crit.settle_speed_mps
        reason = "recovered" if recovered else "not_settled"
    law = ctrl.height_law
    bang_up = getattr(law, "bang_up_s", None)
    bang_down = getattr(law, "bang_down_s", None)
    impulse = 0.0 if push is None else float(np.linalg.norm(push_vec)) * push.duration_s
    if ball is not None:
        impulse = ball.impulse_ns
    com = rec.trimmed("com")
    tau_applied = rec.trimmed("tau_applied")
    qd = rec.trimmed("qvel")[:, robot.mj_dof_index]
    energy = float(np.abs(tau_applied * qd).sum() * scenario.control_dt_s)
    peak = np.abs(tau_applied).max(axis=0) if n else np.zeros(robot.n_joints)
    result_kwargs: dict[str, Any] = dict(
        recovered=bool(recovered),
        reason=reason,
        controller=scenario.controller.type,
        robot=scenario.robot,
        direction_deg=None if push is None else push.direction_deg,
        normalized_impulse=impulse / mass,
        impulse_ns=impulse,
        push_force_n=float(np.linalg.norm(push_vec)) if ball is None else ball.peak_force_n,
        max_com_drift_m=float(np.max(np.hypot(*(com[:, :2] - com0).T))) if n else 0.0,
        max_foot_slip_m=max_slip,
        max_foot_rotation_deg=math.degrees(max_foot_rot),
        min_polygon_margin_m=float(rec.trimmed("polygon_margin").min()) if n else 0.0,
        max_icp_error_m=float(rec.trimmed("icp_error").max()) if n else 0.0,
        max_com_height_m=float(com[:, 2].max()) if n else 0.0,
        min_com_height_m=float(com[:, 2].min()) if n else 0.0,
        bang_up_s=bang_up,
        bang_down_s=bang_down,
        max_friction_ratio=float(rec.trimmed("friction_ratio").max()) if n else 0.0,
        min_rho=float(rec.trimmed("rho_min").min()) if n else 0.0,
        max_base_residual=float(rec.trimmed("base_residual").max()) if n else 0.0,
        max_momentum_error_rel=momentum_err,
        tau_clamped_ticks=int(np.count_nonzero(rec.trimmed("tau_clamped"))),
        qp_max_iterations=int(rec.trimmed("qp_iterations").max()) if n else 0,
        sim_s=sim_s,
        energy_j=energy,
        peak_torque_nm={name: float(x) for name, x in zip(robot.joint_names, peak, strict=True)},
        ticks=n,
        mcap=None,
        contact_duration_s=None if ball is None else ball.contact_duration_s,
        nominal_impulse_ns=None if ball is None else ball.nominal_impulse_ns,
        initial_com_velocity_mps=None if initial is None else initial.com_velocity_mps.tolist(),
        z0_m=z0,
    )
    if log:
        from vhip_wbc.recording.trial_log import trial_log_path, write_trial_recording

        path = trial_log_path(out_dir, scenario, log_name)
        result_kwargs["mcap"] = str(path)
        result_kwargs["wall_s"] = time.perf_counter() - wall0
        write_trial_recording(path, scenario, robot, rec, result_kwargs)
    result_kwargs["wall_s"] = time.perf_counter() - wall0
    return TrialResult(**result_kwargs)


def load_scenario_mapping(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> dict:
    """YAML file + ``--set`` overrides, validated (ScenarioError on bad input)."""
    mapping = apply_overrides(read_scenario_mapping(path), overrides, str(path))
    scenario = parse_scenario(mapping, source=str(path))
    try:  # an unknown robot is bad input too: catch it before anything runs or is written
        load_description(scenario.robot)
    except RobotError as exc:
        raise ScenarioError(str(exc), source=str(path), field="robot") from None
    return mapping


def run_scenario_mapping(
    mapping: dict, *, source: str = "<mapping>", out_dir: Path | None = None, log: bool = False,
    log_name: str | None = None,
) -> dict:
    """Validate and run one trial from a mapping; the JSON-able result dict."""
    scenario = parse_scenario(mapping, source=source)
    return run_trial(scenario, out_dir=out_dir, log=log, log_name=log_name).to_dict()


__all__ = [
    "HeightPhase",
    "ScenarioError",
    "TrialResult",
    "load_scenario_mapping",
    "run_scenario_mapping",
    "run_trial",
]
