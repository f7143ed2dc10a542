"""The standing balance controller: ICP control + a height law + the whole-body QP.

One call per control tick (500 Hz)::

    ξ = c_xy + √(z/g) ċ_xy                                      Eq. (2-9)
    r_cop,d = clamp_polygon(r_cop,r + k_ξ (ξ − ξ_r))            Eq. (2-12), section 5-1
    z̈_d = height law (default PD, Eq. 2-18/5-1, or bang-bang, section 5-1)
    l̇_d,z = m z̈_d ;  l̇_d,xy = (c_xy − r_cop,d)/z (m g + l̇_d,z)   Eq. (5-6)
    (q̈_d, ρ) = QP(l̇_d) ; τ = inverse dynamics                   Eq. (2-17), (2-19)

The references r_cop,r and ξ_r are the same point, the CoM's ground projection in the
initial standing state (DESIGN.md §10: if they differ the ICP feedback settles the CoM at
another equilibrium).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from vhip_wbc.control.height import (
    BangBangHeightLaw,
    DefaultHeightLaw,
    HeightCommand,
    HeightPdGains,
    VerticalMotionParams,
    horizontal_momentum_rate,
)
from vhip_wbc.control.icp import IcpCommand, icp, icp_control
from vhip_wbc.control.support_polygon import SupportPolygon
from vhip_wbc.control.wbc import GRAVITY, Kinematics, WbcParams, WbcSolution, WholeBodyController
from vhip_wbc.robot.model import RobotModel
from vhip_wbc.scenario import ControllerSpec


def vertical_motion_params(robot: RobotModel, spec: ControllerSpec, source: str,
                           z0_m: float | None = None) -> VerticalMotionParams:
    """Scenario values over the robot's description defaults over the thesis's Valkyrie values.

    ``z0_m`` overrides the description's z0 (a trial started at another height,
    ``initial.com_height_m``). ``z_min_m`` (lowering first) is the scenario's, else the
    description's ``height_m.z_min``, unless ``controller.lower_first`` is false.
    """
    desc = robot.description
    robot_defaults = dict(desc.vertical_motion)
    values = {"z0_m": desc.z0_m if z0_m is None else z0_m, "z_max_m": desc.z_max_m}
    if spec.lower_first:
        values["z_min_m"] = spec.z_min_m if spec.z_min_m is not None else desc.z_min_m
    for key in ("zdd_c", "jerk_max", "alpha", "icp_error_min_m", "icp_error_off_m"):
        if key in robot_defaults:
            values[key] = float(robot_defaults[key])
    for key in ("z_max_m", "zdd_c", "jerk_max", "alpha", "icp_error_min_m", "icp_error_off_m"):
        v = getattr(spec, key)
        if v is not None:
            values[key] = v
    params = VerticalMotionParams(
        **values, gains=HeightPdGains(kp=spec.height_kp, kd=spec.height_kd)
    )
    params.validate("controller", file=source)
    return params


@dataclass
class TickOutput:
    tau_nm: np.ndarray
    kin: Kinematics
    icp: IcpCommand
    height: HeightCommand
    ldot_desired_n: np.ndarray
    solution: WbcSolution
    polygon: SupportPolygon


class StandingController:
    def __init__(
        self,
        robot: RobotModel,
        spec: ControllerSpec,
        dt_s: float,
        *,
        wbc_params: WbcParams | None = None,
        source: str = "controller",
        z0_m: float | None = None,
    ):
        self.robot = robot
        self.spec = spec
        self.mass = robot.total_mass_kg
        params = wbc_params or WbcParams(friction_mu=robot.description.friction_mu)
        self.wbc = WholeBodyController(robot, params, dt_s)
        gains = HeightPdGains(kp=spec.height_kp, kd=spec.height_kd)
        self.z0_m = robot.description.z0_m if z0_m is None else float(z0_m)
        if spec.type == "vertical_motion":
            self.height_law = BangBangHeightLaw(
                vertical_motion_params(robot, spec, source, z0_m=self.z0_m), dt_s)
        else:
            self.height_law = DefaultHeightLaw(self.z0_m, gains)
        self.ref_xy = np.zeros(2)

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        self.wbc.set_references_from_state(q)
        kin = self.wbc.update_kinematics(q, v)
        self.ref_xy = kin.com_m[:2].copy()
        self.height_law.reset()

    def tick(self, t_s: float, q: np.ndarray, v: np.ndarray, *, measure: bool = False) -> TickOutput:
        t0 = time.perf_counter() if measure else 0.0
        kin = self.wbc.update_kinematics(q, v)
        t1 = time.perf_counter() if measure else 0.0
        polygon = SupportPolygon.from_points(kin.contact_points_m[:, :2])
        c, cd = kin.com_m, kin.com_vel_mps
        xi = icp(c[:2], cd[:2], c[2])
        icp_cmd = icp_control(xi, self.ref_xy, self.ref_xy, polygon, self.spec.k_xi)
        err = xi - self.ref_xy
        n = float(np.hypot(err[0], err[1]))
        # δ = (r_cop,d − c)·ξ_e/|ξ_e| < 0: the CoM is beyond the base (lower first)
        beyond = n > 0.0 and float((icp_cmd.cop_desired_xy_m - c[:2]) @ err) < 0.0
        height = self.height_law.update(
            t_s, float(c[2]), float(cd[2]), icp_cmd.icp_error_m, icp_cmd.cop_saturated, beyond
        )
        ldot_z = self.mass * height.zdd_d
        ldot = np.empty(3)
        ldot[:2] = horizontal_momentum_rate(
            c[:2], icp_cmd.cop_desired_xy_m, float(c[2]), self.mass, ldot_z, GRAVITY
        )
        ldot[2] = ldot_z
        t2 = time.perf_counter() if measure else 0.0
        sol = self.wbc.solve(ldot, measure=measure)
        if measure:
            sol.timings_s["pinocchio"] = t1 - t0
            sol.timings_s["icp_height"] = t2 - t1
        return TickOutput(sol.tau_nm, kin, icp_cmd, height, ldot, sol, polygon)
