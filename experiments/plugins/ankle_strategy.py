"""An ankle-strategy balance controller with gravity compensation, written against the
public contract only (:mod:`vhip_wbc.contract`): no QP, no package internals.

The classic alternative to a momentum-based QP (contact-force distribution with gravity
compensation, as in Hyon 2007 and Ott et al. 2011), per 2 ms tick:

    ξ = c_xy + ċ_xy / ω,  ω = √(g / z)                         (LIP capture point)
    p = ξ_r + k_ξ (ξ − ξ_r), clamped into the feet's bounding box (the CoP)
    F = m [ω² (c_xy − p), g + kp_z (z0 − z) − kd_z ż]           (ground force for the LIP)
    F_i = w_i F, CoP_i = p shifted into foot i                 (split between the feet by
                                                                 the lateral position of p)
    τ = [h(q, v) − Σ_i J_iᵀ W_i]_joints + K_p (q_nom − q) − K_d q̇  (Pinocchio RNEA terms)

with W_i = [F_i; (CoP_i − o_i) × F_i] the wrench of foot i about its frame origin o_i, in
world coordinates (LOCAL_WORLD_ALIGNED Jacobians). The robot balances by moving its CoP
under the feet (ankle strategy) and holds its posture with joint PD; it neither varies its
CoM height nor uses angular momentum.

Use it from any scenario::

    controller:
      type: experiments.plugins.ankle_strategy:ankle_strategy
      k_xi: 2.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from vhip_wbc.contract import ControllerOutput, RobotState

G = 9.81
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class AnkleStrategyParams:
    """``controller:`` keys. Gains per joint are scaled by the robot's mass / 100 kg."""

    k_xi: float = field(default=2.0, metadata={"lo": 0.0, "lo_open": True})
    height_kp: float = field(default=50.0, metadata={"lo": 0.0})
    height_kd: float = field(default=14.0, metadata={"lo": 0.0})
    joint_kp: float = field(default=400.0, metadata={"lo": 0.0})
    joint_kd: float = field(default=20.0, metadata={"lo": 0.0})
    cop_margin_m: float = field(default=0.01, metadata={"lo": 0.0, "hi": 0.05})


class AnkleStrategy:
    def __init__(self, robot, params: AnkleStrategyParams, dt_s: float):
        self.p = params
        self.model = robot.pin_model
        self.data = self.model.createData()
        self.mass = float(robot.total_mass_kg)
        self.feet = (robot.left_foot_frame, robot.right_foot_frame)
        self.points = [np.asarray(f.contact_points_in_foot_m, float) for f in robot.description.feet]
        scale = self.mass / 100.0
        self.kp = params.joint_kp * scale
        self.kd = params.joint_kd * scale
        self.tau_max = np.asarray(robot.torque_limit_nm, float)
        self.q_nom = np.array([robot.description.nominal_posture_rad.get(n, 0.0) for n in robot.joint_names])

    def reset(self, t_s: float, state: RobotState) -> None:
        pin.centerOfMass(self.model, self.data, state.nominal_q)
        self.ref_xy = self.data.com[0][:2].copy()
        self.z0 = float(self.data.com[0][2]) if state.nominal_com_height_m is None else state.nominal_com_height_m
        self.q_nom = np.asarray(state.nominal_q[7:], float).copy()

    def _feet(self):
        """World contact points per foot, and each foot's origin."""
        out = []
        for fid, pts in zip(self.feet, self.points, strict=True):
            m = self.data.oMf[fid]
            out.append((m.translation.copy(), m.translation + pts @ m.rotation.T))
        return out

    def step(self, t_s: float, state: RobotState) -> ControllerOutput:
        model, data, p = self.model, self.data, self.p
        q, v = state.q, state.v
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        pin.centerOfMass(model, data, q, v)
        h = pin.nonLinearEffects(model, data, q, v)
        c, cd = data.com[0], data.vcom[0]
        omega = math.sqrt(G / c[2])
        xi = c[:2] + cd[:2] / omega
        cop = self.ref_xy + p.k_xi * (xi - self.ref_xy)
        feet = self._feet()
        allpts = np.vstack([pts for _, pts in feet])
        lo = allpts[:, :2].min(axis=0) + p.cop_margin_m
        hi = allpts[:, :2].max(axis=0) - p.cop_margin_m
        cop_d = np.clip(cop, lo, hi)
        zdd = p.height_kp * (self.z0 - c[2]) - p.height_kd * cd[2]
        force = self.mass * np.array([omega**2 * (c[0] - cop_d[0]), omega**2 * (c[1] - cop_d[1]), G + zdd])
        # split between the feet by the lateral position of the CoP between their centres
        centres = [pts.mean(axis=0) for _, pts in feet]
        axis = centres[0][:2] - centres[1][:2]
        s = float(np.clip((cop_d - centres[1][:2]) @ axis / (axis @ axis), 0.0, 1.0))
        weights = (s, 1.0 - s)
        tau = h[6:].copy()
        for (origin, pts), centre, w, fid in zip(feet, centres, weights, self.feet, strict=True):
            if w <= 0.0:
                continue
            f_lo, f_hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
            offset = cop_d - (s * centres[0][:2] + (1 - s) * centres[1][:2])
            cop_i = np.array([*np.clip(centre[:2] + offset, f_lo, f_hi), centre[2]])
            f_i = w * force
            wrench = np.concatenate([f_i, np.cross(cop_i - origin, f_i)])
            jac = pin.getFrameJacobian(model, data, fid, LWA)
            tau -= (jac.T @ wrench)[6:]
        tau += self.kp * (self.q_nom - q[7:]) - self.kd * v[6:]
        tau = np.clip(tau, -self.tau_max, self.tau_max)
        signals = {"icp/reference": self.ref_xy, "icp/error": float(np.hypot(*(xi - self.ref_xy))),
                   "cop/desired": cop_d, "cop/unclamped": cop, "cop/saturated": int(np.any(cop != cop_d)),
                   "ankle/left_share": s}
        return ControllerOutput(tau, signals)

    def summary(self) -> dict:
        return {"z0_m": self.z0}


def ankle_strategy(robot, params: AnkleStrategyParams, dt_s: float) -> AnkleStrategy:
    """The factory the registry calls: ``factory(robot, params, dt_s)``."""
    return AnkleStrategy(robot, params, dt_s)


ankle_strategy.params_type = AnkleStrategyParams
