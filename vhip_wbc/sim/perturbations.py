"""The built-in perturbations behind :class:`vhip_wbc.contract.Perturbation`.

* :class:`ConstantForcePush` (``push.kind: force``, thesis 5-2-1): a constant horizontal
  force at the robot's push site (the chest) over ``[start_s, start_s + duration_s)``;
  MuJoCo's ``xfrc_applied`` acts at the body's CoM, so the force is moved there with its
  moment ``(p_site − p_com) × F``.
* :class:`BallPerturbation` (``push.kind: ball``, thesis 5-2-3): the rope pendulum of
  :mod:`vhip_wbc.sim.ball` hitting a chest plate; the impulse is measured.

Both are decided per physics step. The force push is active at the physics steps k with
``round(start_s / dt) <= k < round((start_s + duration_s) / dt)``, k = ``round(data.time /
dt)``: counting steps, not comparing sums of floating-point time steps with the window's
ends, gives every push exactly its duration (a window 3.2 s + 0.03 s has 30 steps of 1 ms).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from vhip_wbc.robot.model import RobotModel
from vhip_wbc.sim.ball import BallPush
from vhip_wbc.spec import PushSpec

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


class ConstantForcePush:
    """``push.kind: force``: F (N) in the heading frame (0° from behind, 90° from the right)."""

    def __init__(self, robot: RobotModel, spec: PushSpec):
        self.spec = spec
        self.direction_deg: float | None = spec.direction_deg
        self.force_n = np.asarray(spec.force_in_heading_frame(robot.total_mass_kg), dtype=float)
        self.force_n.setflags(write=False)
        self.start_s = spec.start_s
        self.end_s = spec.start_s + spec.duration_s
        self._dt = 0.0
        self._k0 = self._k1 = 0
        self.site = robot.mj_push_site_id
        self.body = -1
        self._applied = False
        self._scale: np.ndarray | None = None  # per pushed physics step, mean force = 1
        self._forces: np.ndarray | None = None  # (steps, 3) world forces of a shaped push

    def extend_model(self, model: mujoco.MjModel, qpos0: np.ndarray) -> None:
        self.body = int(model.site_bodyid[self.site])
        self._dt = float(model.opt.timestep)
        self._k0 = round(self.start_s / self._dt)
        self._k1 = round(self.end_s / self._dt)
        if self.spec.profile != "constant":
            self._scale = profile_scales(self.spec, self._k1 - self._k0, self._dt)
            self._forces = self._scale[:, None] * self.force_n[None, :]
            self._forces.setflags(write=False)

    def geom_id(self, robot_geom_id: int) -> int:
        return int(robot_geom_id)

    def initial_state(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._applied = False
        return qpos, qvel

    def active(self, t_s: float) -> bool:
        """Whether the physics step starting at ``t_s`` is pushed (module docstring)."""
        return self._k0 <= round(t_s / self._dt) < self._k1

    def force_world_n(self, t_s: float) -> np.ndarray:
        if self._forces is None:
            return self.force_n if self.active(t_s) else _ZERO3
        k = round(t_s / self._dt)
        return self._forces[k - self._k0] if self._k0 <= k < self._k1 else _ZERO3

    def point_world_m(self, data: mujoco.MjData) -> np.ndarray:
        return data.site_xpos[self.site]

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if not self.active(data.time):
            if self._applied:
                data.xfrc_applied[self.body] = 0.0
                self._applied = False
            return
        self._applied = True
        f = self.force_n if self._forces is None else self._forces[round(data.time / self._dt) - self._k0]
        arm = data.site_xpos[self.site] - data.xipos[self.body]
        data.xfrc_applied[self.body, :3] = f
        data.xfrc_applied[self.body, 3:] = np.cross(arm, f)

    def after_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        return None

    def idle_from(self, t_s: float) -> bool:
        """Whether ``before_step``/``after_step`` do nothing in every physics step from the
        one starting at ``t_s`` on: the window is over and its force cleared."""
        return self._dt > 0.0 and not self._applied and round(t_s / self._dt) >= self._k1

    def summary(self) -> dict[str, Any]:
        f = float(np.linalg.norm(self.force_n))
        if self._scale is None:
            return {"impulse_ns": f * self.spec.duration_s, "push_force_n": f}
        # a shaped push: the impulse its steps apply (= the constant push's), its peak force
        return {"impulse_ns": f * float(self._scale.sum()) * self._dt,
                "push_force_n": f * float(np.abs(self._scale).max()), "push_profile": self.spec.profile}


def profile_shape(spec: PushSpec, t_s: np.ndarray) -> np.ndarray:
    """The unscaled force shape of ``spec.profile`` at times ``t_s`` from the push's start
    (``half_sine``: sin(π t/T); ``triangle``: 1 − |2t/T − 1|; ``samples``: linear between
    the samples, 0 outside them)."""
    T = spec.duration_s
    if spec.profile == "half_sine":
        return np.sin(np.pi * t_s / T)
    if spec.profile == "triangle":
        return 1.0 - np.abs(2.0 * t_s / T - 1.0)
    if spec.profile == "samples":
        ts = np.array([p[0] for p in spec.profile_samples])
        fs = np.array([p[1] for p in spec.profile_samples])
        return np.interp(t_s, ts, fs, left=0.0, right=0.0)
    return np.ones_like(t_s)


def profile_scales(spec: PushSpec, steps: int, dt_s: float) -> np.ndarray:
    """Per pushed physics step, the force as a multiple of the constant push's F = J/T:
    the shape's mean over each step (5-point Gauss-Legendre), scaled so that the steps'
    sum times dt is exactly the constant push's impulse (F · steps · dt): equal impulse
    whatever the shape."""
    if steps <= 0:
        return np.zeros(0)
    nodes, weights = np.polynomial.legendre.leggauss(5)
    k = np.arange(steps)[:, None]
    t = (k + 0.5 * (nodes[None, :] + 1.0)) * dt_s
    mean = (profile_shape(spec, t) * weights[None, :]).sum(axis=1) * 0.5
    total = float(mean.sum())
    if not total > 0.0:
        raise ValueError(f"push profile {spec.profile!r} has no positive impulse on {steps} steps of {dt_s:g} s")
    return mean * (steps / total)


class BallPerturbation:
    """``push.kind: ball``: :class:`~vhip_wbc.sim.ball.BallPush` behind the contract."""

    def __init__(self, robot: RobotModel, spec: PushSpec):
        assert spec.ball is not None
        self.spec = spec
        self.robot = robot
        self.direction_deg: float | None = spec.direction_deg
        self.ball: BallPush | None = None
        self.site = robot.mj_push_site_id

    @property
    def end_s(self) -> float:
        b = self.ball
        return math.inf if b is None or b.contact_end_s is None else b.contact_end_s

    def extend_model(self, model: mujoco.MjModel, qpos0: np.ndarray) -> mujoco.MjModel:
        self.ball = BallPush(self.robot, self.spec.ball, qpos0)
        return self.ball.model

    def geom_id(self, robot_geom_id: int) -> int:
        assert self.ball is not None
        return self.ball.geom_id(robot_geom_id)

    def initial_state(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self.ball is not None
        self.ball.reset_measurement()
        return self.ball.full_state(qpos, qvel)

    def force_world_n(self, t_s: float) -> np.ndarray:
        assert self.ball is not None
        return self.ball.force_world_n

    def point_world_m(self, data: mujoco.MjData) -> np.ndarray:
        return data.site_xpos[self.site]

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        assert self.ball is not None
        self.ball.before_step(data)

    def after_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        assert self.ball is not None
        self.ball.after_step(model, data)

    def summary(self) -> dict[str, Any]:
        b = self.ball
        assert b is not None
        return {"impulse_ns": b.impulse_ns, "push_force_n": b.peak_force_n,
                "contact_duration_s": b.contact_duration_s, "nominal_impulse_ns": b.nominal_impulse_ns}


def force_push(robot: RobotModel, params: object, push: PushSpec) -> ConstantForcePush:
    """Factory of ``push.kind: force`` (its parameters are the push section's own keys)."""
    return ConstantForcePush(robot, push)


def ball_push(robot: RobotModel, params: object, push: PushSpec) -> BallPerturbation:
    """Factory of ``push.kind: ball``."""
    return BallPerturbation(robot, push)


#: registered perturbation kinds (``push.kind``), resolved like controllers
BUILTIN = {
    "force": "vhip_wbc.sim.perturbations:force_push",
    "ball": "vhip_wbc.sim.perturbations:ball_push",
}
