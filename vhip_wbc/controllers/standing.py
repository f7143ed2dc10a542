"""The thesis's standing balance controller: ICP control + a height law + the whole-body QP.

One call per control tick (500 Hz)::

    ξ = c_xy + √(z/g) ċ_xy                                      Eq. (2-9)
    r_cop,d = clamp_polygon(r_cop,r + k_ξ (ξ − ξ_r))            Eq. (2-12), section 5-1
    z̈_d = height law (default PD, Eq. 2-18/5-1, or bang-bang, section 5-1)
    l̇_d,z = m z̈_d ;  l̇_d,xy = (c_xy − r_cop,d)/z (m g + l̇_d,z)   Eq. (5-6)
    (q̈_d, ρ) = QP(l̇_d) ; τ = inverse dynamics                   Eq. (2-17), (2-19)

The references r_cop,r and ξ_r are the same point, the CoM's ground projection in the
nominal standing posture (if they differ, the ICP feedback settles the CoM at another
equilibrium and it drifts by centimetres). Built through the registry as ``default``
(constant height) and ``vertical_motion`` (section 5-1), see
:mod:`vhip_wbc.controllers.thesis`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from vhip_wbc.constants import GRAVITY_MPS2
from vhip_wbc.contract import ControllerOutput, RobotState
from vhip_wbc.control import kernels
from vhip_wbc.control.capture_trigger import NO_FIRE, PredictiveTrigger, TriggerDecision
from vhip_wbc.control.height import (
    BangBangHeightLaw,
    DefaultHeightLaw,
    HeightPhase,
    horizontal_momentum_rate_into,
)
from vhip_wbc.control.support_polygon import SupportPolygon
from vhip_wbc.control.wbc import Kinematics, WbcParams, WbcSolution, WholeBodyController
from vhip_wbc.controllers.params import ThesisParams, vertical_motion_params
from vhip_wbc.exceptions import ControllerFailure
from vhip_wbc.robot.model import RobotModel


def qp_signals(sol: WbcSolution, ldot_desired_n: np.ndarray) -> dict[str, Any]:
    """The whole-body QP's per-tick signals, shared by the standing and walking controllers."""
    rho_min = sol.rho_min
    if rho_min != rho_min:  # not given (or a NaN ρ): from ρ itself
        rho_min = float(sol.rho.min())
    return {
        "torque/desired": sol.tau_desired_nm,
        "torque/clamped": sol.tau_clamped,
        "momentum/ldot_desired": ldot_desired_n,
        "momentum/ldot_achieved": sol.momentum_rate_achieved[:3],
        "momentum/kdot_achieved": sol.momentum_rate_achieved[3:],
        "qp/status": sol.status,
        "qp/iterations": sol.iterations,
        "qp/solve_time": sol.solve_time_s,
        "qp/base_residual": sol.base_residual,
        "qp/rho_min": rho_min,
        "contact/qp_forces": sol.contact_forces_n,
    }


def check_solution(sol: WbcSolution, t_s: float) -> None:
    """ControllerFailure, with the QP's status, iterations and tick, if the QP failed."""
    if sol.status != 0:
        raise ControllerFailure(
            f"whole-body QP not solved at t = {t_s:.3f} s (proxsuite status {sol.status}, "
            f"{sol.iterations} iterations)",
            details={"qp_status": sol.status, "qp_iterations": sol.iterations, "t_s": t_s})


class StandingController:
    """``default`` / ``vertical_motion`` for ``motion: standing`` (the public contract)."""

    def __init__(self, robot: RobotModel, params: ThesisParams, dt_s: float, *,
                 vertical_motion: bool, source: str = "controller",
                 wbc_params: WbcParams | None = None):
        self.robot = robot
        self.params = params
        self.vertical_motion = vertical_motion
        self.source = source
        self.dt_s = dt_s
        self.mass = robot.total_mass_kg
        # the predictive trigger's momentum hold (trigger_momentum_weight) needs the optional
        # angular-momentum rows and brakes the freed trunk by the joint-limit q̈ bounds; off,
        # the QP is the thesis's (Table A-1), bit for bit
        self.hold_momentum = (vertical_motion and params.trigger == "predictive"
                              and params.trigger_momentum_weight > 0.0 and wbc_params is None)
        self.wbc = WholeBodyController(
            robot, wbc_params or WbcParams(friction_mu=robot.description.friction_mu,
                                           angular_momentum_task=self.hold_momentum,
                                           joint_limit_horizon_s=params.trigger_momentum_limit_horizon_s
                                           if self.hold_momentum else 0.0), dt_s)
        self._kdot_zero = np.zeros(3)
        self._hold_w = np.empty(3)
        self._hold_state = 0  # 0 armed, 1 holding, 2 released for the rest of the episode
        self._hold_level = 0.0  # 1 = the full hold, 0 = Table A-1
        self.z0_m = robot.description.z0_m
        self.trigger: PredictiveTrigger | None = None
        self.f_ext_xy_n = np.zeros(2)
        self._vcom_prev: np.ndarray | None = None
        self._push_onset_s: float | None = None  # when |f̂| last rose above push_onset_n
        self._last_onset_s: float | None = None  # the same, kept after the push (trigger_window_s)
        self._t_s = 0.0
        self.height_law = self._height_law(self.z0_m)
        self.ref_xy = np.zeros(2)
        self.solution: WbcSolution | None = None

    def _height_law(self, z0_m: float) -> DefaultHeightLaw | BangBangHeightLaw:
        if self.vertical_motion:
            vm = vertical_motion_params(self.robot, self.params, self.source, z0_m)
            if self.params.trigger == "predictive":
                levels = (1.0,) if self.params.trigger_strength == "full" else (0.25, 0.5, 0.75, 1.0)
                self.trigger = PredictiveTrigger(vm.z0_m, vm.z_max_m, vm.zdd_c, vm.z_min_m,
                                                 levels=levels, margin_m=self.params.trigger_margin_m,
                                                 margin_heel_m=self.params.trigger_margin_heel_m)
            return BangBangHeightLaw(vm, self.dt_s)
        return DefaultHeightLaw(z0_m, self.params.gains)

    def _trigger_decision(self, kin: Kinematics, polygon: SupportPolygon, err: np.ndarray,
                          n: float, reach_extra_m: float = 0.0) -> TriggerDecision | None:
        """The predictive trigger's decision of this tick (None: the thesis's threshold)."""
        if self.trigger is None:
            return None
        law = self.height_law
        if n <= 0.0 or not isinstance(law, BangBangHeightLaw) or law.phase != HeightPhase.IDLE:
            return NO_FIRE
        window = self.params.trigger_window_s
        if window is not None and (self._last_onset_s is None or self._t_s - self._last_onset_s > window):
            return NO_FIRE
        gain = accel = left = 0.0
        if self.params.anticipate_s > 0.0:
            gain = float(self.f_ext_xy_n @ (err / n)) / self.mass * self.params.anticipate_s
        if self.params.push_duration_s > 0.0 and self._push_onset_s is not None:
            accel = float(self.f_ext_xy_n @ (err / n)) / self.mass
            left = max(0.0, self.params.push_duration_s - (self._t_s - self._push_onset_s))
        forward = kin.foot_rot[0][:2, 0] + kin.foot_rot[1][:2, 0]  # the feet's mean heading
        return self.trigger.decide(kin.com_m[:2], kin.com_vel_mps[:2], err / n,
                                   polygon.vertices_xy, reach_extra_m, gain, accel, left,
                                   forward_xy=forward)

    @property
    def observes_disturbance(self) -> bool:
        """The force estimate runs only for the predictive trigger that uses it."""
        return self.trigger is not None and (
            self.params.anticipate_s > 0.0 or self.params.push_duration_s > 0.0
            or self.params.trigger_window_s is not None)

    def _observe_disturbance(self, kin: Kinematics) -> None:
        """Momentum-based estimate of the horizontal external force (N): m Δċ/Δt minus the
        contact force the QP asked for on the last tick, low-passed (time constant 10 ms)."""
        v = kin.com_vel_mps[:2]
        if self._vcom_prev is not None and self.solution is not None:
            raw = (self.mass * (v - self._vcom_prev) / self.dt_s
                   - self.solution.contact_forces_n[:, :2].sum(axis=0))
            a = self.dt_s / (0.01 + self.dt_s)
            self.f_ext_xy_n = self.f_ext_xy_n + a * (raw - self.f_ext_xy_n)
        self._vcom_prev = v.copy()
        big = float(np.hypot(self.f_ext_xy_n[0], self.f_ext_xy_n[1])) > self.params.push_onset_n
        if big and self._push_onset_s is None:
            self._push_onset_s = self._t_s
            self._last_onset_s = self._t_s
        elif not big:
            self._push_onset_s = None

    def reset(self, t_s: float, state: RobotState) -> None:
        """References from the nominal posture the scenario asks for (``state.nominal_q``)."""
        z0 = state.nominal_com_height_m
        if z0 is not None and z0 != self.z0_m:
            self.z0_m = float(z0)
            self.height_law = self._height_law(self.z0_m)
        q = state.nominal_q
        self.wbc.set_references_from_state(q)
        kin = self.wbc.update_kinematics(q, np.zeros(self.robot.nv))
        self.ref_xy = kin.com_m[:2].copy()
        self.height_law.reset()
        self.f_ext_xy_n = np.zeros(2)
        self._vcom_prev = None
        self._push_onset_s = None
        self._last_onset_s = None
        self._hold_state = 0
        self._hold_level = 0.0

    def step(self, t_s: float, state: RobotState) -> ControllerOutput:
        profile = self.params.profile
        t0 = time.perf_counter() if profile else 0.0
        kin = self.wbc.update_kinematics(state.q, state.v)
        t1 = time.perf_counter() if profile else 0.0
        c, cd = kin.com_m, kin.com_vel_mps
        # ξ (Eq. 2-9), r_cop,d = r_cop,r + k_ξ (ξ − ξ_r) clamped into the support polygon of
        # the feet's contact points (Eq. 2-12): one compiled call, the numbers of
        # SupportPolygon.from_points + icp + icp_control
        xi, cop_raw, cop_d = np.empty(2), np.empty(2), np.empty(2)
        # and δ = (r_cop,d − c)·ξ_e (the sign of δ/|ξ_e|) in the same call
        saturated, icp_error, delta = kernels.icp_command_delta(kin.contact_points_m, c, cd, self.ref_xy,
                                                                self.params.k_xi, GRAVITY_MPS2, xi, cop_raw, cop_d)
        n = icp_error
        # δ/|ξ_e| < 0: the CoM is beyond the base (lower first)
        beyond = n > 0.0 and delta < 0.0
        self._t_s = t_s
        if self.observes_disturbance:
            self._observe_disturbance(kin)
        decision = None
        if self.trigger is not None:
            polygon = SupportPolygon.from_points(kin.contact_points_m[:, :2])
            decision = self._trigger_decision(kin, polygon, xi - self.ref_xy, n)
        c_z = float(c[2])
        height = self.height_law.update(t_s, c_z, float(cd[2]), icp_error, saturated, beyond, trigger=decision)
        zdd = height.zdd_d
        ldot = np.empty(3)
        ldot[2] = ldot_z = self.mass * zdd
        cx, cy = c[:2].tolist()
        dx, dy = cop_d.tolist()
        horizontal_momentum_rate_into(ldot, cx, cy, dx, dy, c_z, self.mass, ldot_z, GRAVITY_MPS2)
        if self.hold_momentum:
            self._hold_momentum(height.phase != HeightPhase.IDLE, bool(saturated))
        t2 = time.perf_counter() if profile else 0.0
        sol = self.wbc.solve(ldot, measure=profile)
        self.solution = sol  # the last QP solution, for tests and diagnostics
        check_solution(sol, t_s)
        signals = qp_signals(sol, ldot)
        signals.update({
            "icp/reference": self.ref_xy,
            "icp/error": icp_error,
            "cop/desired": cop_d,
            "cop/unclamped": cop_raw,
            "cop/saturated": saturated,
            "height/phase": int(height.phase),
            "height/zdd_desired": height.zdd_d,
            "height/z_ref": height.z_ref_m,
            "busy": int(height.phase != HeightPhase.IDLE),
        })
        if self.hold_momentum:
            signals["trigger/momentum_hold"] = self._hold_level
        if decision is not None:
            signals["trigger/margin"] = float(min(decision.margin_m, 1.0))
            signals["trigger/fire"] = int(decision.fire)
            signals["disturbance/force_xy"] = self.f_ext_xy_n
        if profile:
            signals["profile/pinocchio"] = t1 - t0
            signals["profile/icp_height"] = t2 - t1
            for name, value in sol.timings_s.items():
                signals[f"profile/{name}"] = value
        return ControllerOutput(sol.tau_nm, signals)

    def _hold_momentum(self, episode: bool, saturated: bool) -> None:
        """``trigger_momentum_weight``: in a height episode (the law away from IDLE), from the
        first tick r_cop,d is saturated on the polygon's edge (the reach the capture test uses)
        to the first tick it is not, ask k̇_xy = 0 about the CoM, i.e. the CMP on the CoP,
        section 5-1's assumption (Eq. 2-6, 5-6), with the chest, spine and arm posture weights
        × ``trigger_posture_scale``; then back to Table A-1 linearly over
        ``trigger_momentum_return_s`` (once per episode: a CoP grazing the edge would toggle
        the trunk's tasks between nothing and full weight every few ticks)."""
        p = self.params
        if not episode:
            self._hold_state = 0
        elif self._hold_state == 0 and saturated:
            self._hold_state = 1
        elif self._hold_state == 1 and not saturated:
            self._hold_state = 2
        if self._hold_state == 1:
            self._hold_level = 1.0
        elif self._hold_level > 0.0:
            r = p.trigger_momentum_return_s
            self._hold_level = max(0.0, self._hold_level - self.dt_s / r) if r > 0.0 else 0.0
        b = self._hold_level
        self._hold_w[:2] = p.trigger_momentum_weight * b
        self._hold_w[2] = 0.0
        sc = 1.0 - b * (1.0 - p.trigger_posture_scale)
        self.wbc.set_angular_momentum_task(self._kdot_zero, self._hold_w, scale_chest=sc,
                                           scale_spine=sc, scale_posture=sc)

    def summary(self) -> dict[str, Any]:
        law = self.height_law
        z_max = law.params.z_max_m if isinstance(law, BangBangHeightLaw) else (
            self.params.z_max_m if self.params.z_max_m is not None else self.robot.description.z_max_m)
        return {"z0_m": self.z0_m, "z_max_m": float(z_max),
                "bang_up_s": getattr(law, "bang_up_s", None),
                "bang_down_s": getattr(law, "bang_down_s", None)}
