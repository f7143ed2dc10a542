"""A consistent whole-body initial state from CoM targets (scenario ``initial:``).

Thesis 7-1-1 ("standing tests for lowering the CoM height"): give the robot an initial
CoM velocity, possibly with the CoM outside the support polygon, as in the landing after
a long jump. The state is solved on the Pinocchio model, with both feet flat where the
nominal standing state puts them:

* posture: Gauss-Newton on the base and the leg joints (the joints supporting the feet;
  the rest stay at the nominal posture) for the residual
  ``[log6(ᵒM_f,d⁻¹ ᵒM_f) for both feet; c − c_d; log3(R_pelvis)]`` (18 rows), with
  ``c_d = c_nominal + (Δx, Δy, z_d − z_nominal)``;
* velocity: the same rows, linearized: ``J_feet v = 0``, ``J_c v = ċ_d``,
  ``ω_pelvis = 0`` (upper-body joints at rest), solved for the base twist and the leg
  joint rates.

The posture solved with zero offset is the *nominal* state at the requested height: the
controller's references (posture, r_cop,r = ξ_r = its CoM) and its z0 come from it, so
that an offset or a velocity is a disturbance from that equilibrium. A target the legs
cannot reach with the feet flat on the floor (or that needs a joint beyond its range) is a
:class:`~vhip_wbc.exceptions.ParameterError` naming the ``initial.*`` field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vhip_wbc.exceptions import ParameterError
from vhip_wbc.robot.model import RobotModel
from vhip_wbc.spec import InitialStateSpec

_LOCAL = pin.ReferenceFrame.LOCAL
TOLERANCE = 1e-9
MAX_ITERATIONS = 100


@dataclass(frozen=True)
class InitialState:
    """MuJoCo (qpos, qvel) to start from, the nominal Pinocchio q at the same height, and
    the nominal CoM (world, m); ``com_height_m`` = z0 for the controller."""

    qpos_mj: np.ndarray
    qvel_mj: np.ndarray
    q_nominal: np.ndarray
    com_nominal_m: np.ndarray
    com_m: np.ndarray
    com_velocity_mps: np.ndarray

    @property
    def com_height_m(self) -> float:
        return float(self.com_nominal_m[2])


def _leg_dofs(robot: RobotModel) -> np.ndarray:
    """Velocity indices of the base and the joints that support a foot frame."""
    pm = robot.pin_model
    idx = set(range(6))
    for frame in (robot.left_foot_frame, robot.right_foot_frame):
        for jid in pm.supports[pm.frames[frame].parentJoint]:
            if jid > 1:  # 0 universe, 1 free flyer
                idx.add(pm.joints[jid].idx_v)
    return np.array(sorted(idx), dtype=int)


class _Problem:
    def __init__(self, robot: RobotModel, q_ref: np.ndarray):
        self.robot = robot
        self.model = robot.pin_model
        self.data = self.model.createData()
        self.dofs = _leg_dofs(robot)
        pin.framesForwardKinematics(self.model, self.data, q_ref)
        self.feet = (robot.left_foot_frame, robot.right_foot_frame)
        self.foot_targets = [self.data.oMf[f].copy() for f in self.feet]
        self.pelvis = robot.pelvis_frame

    def rows(self, q: np.ndarray, com_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual (18) and its Jacobian (18 × nv) at q."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        com = pin.centerOfMass(m, d, q)
        res, jac = [], []
        for f, target in zip(self.feet, self.foot_targets, strict=True):
            err = pin.log6(target.actInv(d.oMf[f])).vector
            res.append(err)
            jac.append(pin.Jlog6(target.actInv(d.oMf[f])) @ pin.getFrameJacobian(m, d, f, _LOCAL))
        res.append(com - com_target)
        jac.append(pin.jacobianCenterOfMass(m, d, q))
        rot = d.oMf[self.pelvis].rotation
        res.append(pin.log3(rot))
        jac.append(pin.Jlog3(rot) @ pin.getFrameJacobian(m, d, self.pelvis, _LOCAL)[3:])
        return np.concatenate(res), np.vstack(jac)

    def solve(self, q0: np.ndarray, com_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = q0.copy()
        res = np.zeros(18)
        for _ in range(MAX_ITERATIONS):
            res, jac = self.rows(q, com_target)
            if np.max(np.abs(res)) < TOLERANCE:
                break
            js = jac[:, self.dofs]
            step = np.linalg.solve(js.T @ js + 1e-10 * np.eye(len(self.dofs)), -js.T @ res)
            dv = np.zeros(self.model.nv)
            dv[self.dofs] = step
            q = pin.integrate(self.model, q, dv)
        return q, res


def _check(problem: _Problem, q: np.ndarray, res: np.ndarray, field: str, source: str,
           what: str) -> None:
    pm = problem.model
    if np.max(np.abs(res)) > 1e-6:
        dz = [float(problem.data.oMf[f].translation[2] - t.translation[2])
              for f, t in zip(problem.feet, problem.foot_targets, strict=True)]
        k = int(np.argmax(np.abs(dz)))
        side = ("left", "right")[k]
        where = (f"puts the {side} foot {-1000 * dz[k]:.1f} mm through the floor"
                 if dz[k] < 0 else f"lifts the {side} foot {1000 * dz[k]:.1f} mm off the floor")
        raise ParameterError(
            f"{what} is out of the legs' reach: no posture with both feet flat on the floor "
            f"(the closest {where}, CoM error {1000 * np.linalg.norm(res[12:15]):.1f} mm)",
            source=source, field=field)
    lo, hi = pm.lowerPositionLimit[7:], pm.upperPositionLimit[7:]
    bad = np.flatnonzero((q[7:] < lo - 1e-9) | (q[7:] > hi + 1e-9))
    if bad.size:
        j = int(bad[0])
        name = problem.robot.joint_names[j]
        raise ParameterError(
            f"{what} needs {name} = {q[7 + j]:.3f} rad, outside its range "
            f"[{lo[j]:.3f}, {hi[j]:.3f}] (the foot would go through the floor)",
            source=source, field=field)


def solve_initial_state(robot: RobotModel, spec: InitialStateSpec,
                        source: str = "<scenario>") -> InitialState:
    """The initial state of ``spec`` (see the module docstring); ParameterError if infeasible."""
    qpos0, _ = robot.standing_state()
    q_std = robot.q_pin(qpos0)
    problem = _Problem(robot, q_std)
    com_std = pin.centerOfMass(problem.model, problem.data, q_std).copy()
    com_nom = com_std.copy()
    q_nom = q_std
    if spec.com_height_m is not None:
        com_nom[2] = spec.com_height_m
        q_nom, res = problem.solve(q_std, com_nom)
        _check(problem, q_nom, res, "initial.com_height_m", source,
               f"a CoM height of {spec.com_height_m:g} m")
    com_init = com_nom.copy()
    com_init[:2] += spec.com_offset_m
    q = q_nom
    if any(spec.com_offset_m):
        q, res = problem.solve(q_nom, com_init)
        _check(problem, q, res, "initial.com_offset_m", source,
               f"a CoM offset of {list(spec.com_offset_m)} m")
    vel = np.asarray(spec.com_velocity_mps, dtype=float)
    v = np.zeros(problem.model.nv)
    if vel.any():
        _, jac = problem.rows(q, com_init)
        rhs = np.zeros(18)
        rhs[12:15] = vel
        js = jac[:, problem.dofs]
        sol, *_ = np.linalg.lstsq(js, rhs, rcond=None)
        v[problem.dofs] = sol
        if np.max(np.abs(js @ sol - rhs)) > 1e-6:
            raise ParameterError("no joint velocity gives this CoM velocity with the feet at "
                                "rest (singular legs)", source=source,
                                field="initial.com_velocity_mps")
    pin.centerOfMass(problem.model, problem.data, q, v)
    return InitialState(
        qpos_mj=robot.qpos_mj(q), qvel_mj=robot.qvel_mj(q, v), q_nominal=q_nom,
        com_nominal_m=com_nom, com_m=problem.data.com[0].copy(),
        com_velocity_mps=problem.data.vcom[0].copy())
