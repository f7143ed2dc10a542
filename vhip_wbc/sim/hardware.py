"""The model-to-robot gap: what separates a perfect simulation from a robot (``hardware:``).

The thesis's hardware results differ from its simulations (5-2-2: Valkyrie +7 % on hardware
against +9 % simulated; 5-2-3: Atlas no gain over 60 ball pushes), and it names the
suspects — "less accurate sensing and the stiction in the hydraulic system" (5-3), "good
state estimation and control of the center of pressure" (7-2). This module puts each of
them between any controller (the user's included) and MuJoCo, all optional and off by
default (:class:`vhip_wbc.spec.HardwareSpec`):

* **sensing** (:class:`Sensor`, the loop's ``Trial.sensor``): the controller is told the
  state of ``latency_ticks`` ticks ago plus white Gaussian noise on base position,
  orientation (a random rotation vector applied in the base frame), base linear/angular
  velocity and joint positions/velocities; a CoM-estimate bias is a model error (below);
* **actuation** (:class:`Actuator`, the simulator's ``actuator``): per physics step the
  command of ``delay_ticks`` ticks ago, through a first-order lag τ̇ = 2π f_c (τ_cmd − τ)
  (exact discretisation ``τ += (1 − e^{−2π f_c dt})(τ_cmd − τ)``), plus per-tick white
  noise, clipped to a fraction of the model's torque limits; joint friction: Coulomb as
  MuJoCo's ``frictionloss`` (a constraint, so a joint at rest is held up to it), viscous
  added to MuJoCo's joint damping, and a break-away (stiction) dead band: while
  ``|q̇| < stiction_velocity_radps`` the first ``stiction_nm − coulomb_nm`` of the motor
  torque is lost;
* **model error** (:func:`controller_robot`): the controller's Pinocchio model — every
  inertia scaled, named links' masses and CoMs moved, and the pelvis CoM moved so that the
  whole-body CoM estimate is off by ``sensing.com_bias_m`` (m_pelvis δ = M b) — while
  MuJoCo and the harness's observer keep the true robot;
* **ground**: the floor's friction coefficient (ground and foot geoms of a copy of the
  MuJoCo model; the shared, cached model is never changed).

Determinism: one ``numpy.random.SeedSequence(hardware.seed)`` spawns independent streams
for the per-draw parameters, the sensor and the actuator; every tick draws the same
number of normals whatever is switched on, so switching one factor on or off leaves the
others' realisations unchanged (common random numbers across a sensitivity study), and a
search's trials of one draw differ only in the push.

What the hardware did is logged as signals (``hardware/...``): the torque applied over the
previous control tick (mean of its physics steps; ``tau_applied`` in the recording stays
the command), the friction's dead-band loss and the state error the controller was given.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from vhip_wbc.contract import ControllerOutput
from vhip_wbc.exceptions import ParameterError
from vhip_wbc.robot.model import RobotModel
from vhip_wbc.spec import ActuationSpec, HardwareSpec, SensingSpec

#: the smallest floor friction a per-draw spread may give
MIN_GROUND_FRICTION = 0.05


@dataclass(frozen=True)
class HardwareDraw:
    """The per-draw (per-seed) parameters of one trial's hardware."""

    mass_scale: float
    com_bias_m: tuple[float, float]
    #: added to the floor's friction coefficient (the spec's, else the robot's); None:
    #: the floor is not changed
    ground_friction_offset: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"mass_scale": self.mass_scale, "com_bias_m": list(self.com_bias_m)}


def streams(seed: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """Independent generators (draw, sensor, actuator) of ``hardware.seed``."""
    draw, sensor, actuator = np.random.SeedSequence(int(seed)).spawn(3)
    return (np.random.default_rng(draw), np.random.default_rng(sensor),
            np.random.default_rng(actuator))


def draw_parameters(spec: HardwareSpec, rng: np.random.Generator) -> HardwareDraw:
    """The per-draw parameters (always 4 normals, in this order, whatever is enabled)."""
    z = rng.standard_normal(4)
    m = spec.model
    s = spec.sensing
    g = spec.ground
    mass_scale = m.mass_scale * max(0.1, 1.0 + m.mass_scale_sigma * float(z[0]))
    bias = (s.com_bias_m[0] + s.com_bias_sigma_m * float(z[1]),
            s.com_bias_m[1] + s.com_bias_sigma_m * float(z[2]))
    offset = g.friction_sigma * float(z[3]) if g.enabled else None
    return HardwareDraw(mass_scale=mass_scale, com_bias_m=bias, ground_friction_offset=offset)


# --------------------------------------------------------------------------------------
# model error


def controller_robot(robot: RobotModel, spec: HardwareSpec, draw: HardwareDraw) -> RobotModel:
    """The robot the controller is built with: ``robot`` itself when its model is exact,
    else a shallow copy with a modified Pinocchio model (and total mass)."""
    links = spec.model.links
    if draw.mass_scale == 1.0 and not links and draw.com_bias_m == (0.0, 0.0):
        return robot
    pm = robot.pin_model.copy()
    mj = robot.mj_model
    if draw.mass_scale != 1.0:
        s = draw.mass_scale
        for j in range(1, pm.njoints):
            inertia = pm.inertias[j]
            pm.inertias[j] = pin.Inertia(inertia.mass * s, inertia.lever.copy(), inertia.inertia * s)
    for link in links:
        fid = pm.getFrameId(link.body, pin.FrameType.BODY)
        body = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, link.body)
        if fid >= pm.nframes or body < 0:
            raise ParameterError(f"the robot has no link (MJCF body) named {link.body!r}",
                                 field=f"hardware.model.links.{link.body}")
        frame = pm.frames[fid]
        j = frame.parentJoint
        com_link = np.asarray(mj.body_ipos[body], dtype=float)
        m_link = float(mj.body_mass[body]) * draw.mass_scale
        c = frame.placement.act(com_link)
        offset = np.asarray(link.com_offset_m, dtype=float)
        moved = frame.placement.act(com_link + offset)
        zero = np.zeros((3, 3))
        inertia = pm.inertias[j]
        if offset.any():  # move the link's mass from its CoM to the offset one
            inertia = inertia + pin.Inertia(m_link, moved, zero) + pin.Inertia(-m_link, c, zero)
        if link.mass_offset_kg:
            inertia = inertia + pin.Inertia(link.mass_offset_kg, moved, zero)
        if not inertia.mass > 0.0:
            raise ParameterError(f"the link's body mass would be {inertia.mass:g} kg",
                                 field=f"hardware.model.links.{link.body}.mass_offset_kg")
        pm.inertias[j] = inertia
    bias = np.array([draw.com_bias_m[0], draw.com_bias_m[1], 0.0])
    if bias.any():  # pelvis (the free flyer's body) CoM moved: m_pelvis δ = M b
        total = float(pin.computeTotalMass(pm))
        root = pm.inertias[1]
        delta = bias * total / root.mass
        pm.inertias[1] = pin.Inertia(root.mass, root.lever + delta, root.inertia.copy())
    out = copy.copy(robot)
    out.pin_model = pm
    out.total_mass_kg = float(pin.computeTotalMass(pm))
    return out


# --------------------------------------------------------------------------------------
# sensing


def _quat_mul_xyzw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz])


class Sensor:
    """``Trial.sensor``: the state of ``latency_ticks`` ticks ago, with noise (module doc)."""

    def __init__(self, spec: SensingSpec, nq: int, nv: int, rng: np.random.Generator):
        self.spec = spec
        self.rng = rng
        nj = nv - 6
        self.latency = int(spec.latency_ticks)
        self._q = np.zeros((self.latency + 1, nq))
        self._v = np.zeros((self.latency + 1, nv))
        self._n = 0
        self._sigma = np.concatenate([
            np.full(3, spec.base_position_noise_m), np.full(3, spec.base_orientation_noise_rad),
            np.full(nj, spec.joint_position_noise_rad),
            np.full(3, spec.base_velocity_noise_mps), np.full(3, spec.base_angular_velocity_noise_radps),
            np.full(nj, spec.joint_velocity_noise_radps)])
        self._nj = nj
        self.position_error_m = 0.0
        self.velocity_error_rms = 0.0

    def measure(self, t_s: float, q_true: np.ndarray, v_true: np.ndarray, q_out: np.ndarray,
                v_out: np.ndarray) -> None:
        k = self._n % (self.latency + 1)
        self._q[k] = q_true
        self._v[k] = v_true
        self._n += 1
        # the oldest sample kept: latency ticks ago (the first one until there are enough)
        old = (self._n - 1 - self.latency) % (self.latency + 1) if self._n > self.latency else 0
        q_out[:] = self._q[old]
        v_out[:] = self._v[old]
        e = self.rng.standard_normal(self._sigma.size) * self._sigma
        nj = self._nj
        q_out[:3] += e[:3]
        rot = e[3:6]
        angle = float(np.linalg.norm(rot))
        if angle > 0.0:
            half = 0.5 * angle
            dq = np.concatenate([rot / angle * math.sin(half), [math.cos(half)]])
            quat = _quat_mul_xyzw(q_out[3:7], dq)
            q_out[3:7] = quat / np.linalg.norm(quat)
        q_out[7:] += e[6:6 + nj]
        v_out += e[6 + nj:]
        self.position_error_m = float(np.linalg.norm(q_out[:3] - q_true[:3]))
        self.velocity_error_rms = float(np.sqrt(np.mean((v_out[6:] - v_true[6:]) ** 2))) if nj else 0.0


# --------------------------------------------------------------------------------------
# actuation


class Actuator:
    """``Simulator.actuator``: delay, lag, noise, limits and stiction (module doc)."""

    def __init__(self, spec: ActuationSpec, robot: RobotModel, substeps: int, physics_dt_s: float,
                 rng: np.random.Generator, friction_mask: np.ndarray):
        self.spec = spec
        self.rng = rng
        self.substeps = int(substeps)
        nj = robot.n_joints
        self.delay = int(spec.delay_ticks)
        self._ring = np.zeros((self.delay + 1, nj))
        self._ticks = 0
        self._sub = 0
        self._target = np.zeros(nj)
        self._noise = np.zeros(nj)
        self._tau = np.zeros(nj)
        self._started = False
        self.alpha = (1.0 if spec.bandwidth_hz is None else
                      1.0 - math.exp(-2.0 * math.pi * spec.bandwidth_hz * physics_dt_s))
        self.limit = np.asarray(robot.torque_limit_nm, dtype=float) * spec.torque_limit_scale
        self.dof = np.asarray(robot.mj_dof_index, dtype=int)
        band = max(0.0, spec.stiction_nm - spec.coulomb_nm)
        self.band = np.where(friction_mask, band, 0.0)
        self._use_band = bool(band > 0.0 and friction_mask.any())
        self.applied_sum = np.zeros(nj)
        self.lost_sum = np.zeros(nj)
        self.applied_last_tick = np.zeros(nj)
        self.lost_last_tick = np.zeros(nj)

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, tau_cmd: np.ndarray,
              ctrl_index: np.ndarray) -> None:
        if self._sub == 0:  # the first physics step of a control tick: a new command
            if not self._started:
                self._ring[:] = tau_cmd
                self._tau[:] = tau_cmd
                self._started = True
            self._ring[self._ticks % (self.delay + 1)] = tau_cmd
            self._target = self._ring[(self._ticks - self.delay) % (self.delay + 1)] \
                if self._ticks >= self.delay else self._ring[0]
            self._noise = self.rng.standard_normal(self._tau.size) * self.spec.torque_noise_nm
            self._ticks += 1
            self.applied_sum[:] = 0.0
            self.lost_sum[:] = 0.0
        self._tau += self.alpha * (self._target - self._tau)
        tau = np.clip(self._tau + self._noise, -self.limit, self.limit)
        if self._use_band:
            stuck = np.abs(data.qvel[self.dof]) < self.spec.stiction_velocity_radps
            lost = np.where(stuck, np.clip(tau, -self.band, self.band), 0.0)
            tau = tau - lost
            self.lost_sum += lost
        data.ctrl[ctrl_index] = tau
        self.applied_sum += tau
        self._sub += 1
        if self._sub == self.substeps:
            self._sub = 0
            self.applied_last_tick[:] = self.applied_sum / self.substeps
            self.lost_last_tick[:] = self.lost_sum / self.substeps


# --------------------------------------------------------------------------------------
# the layer


class HardwareController:
    """Wraps any controller: its output plus the hardware's signals (``hardware/...``)."""

    def __init__(self, inner: Any, layer: HardwareLayer):
        self.inner = inner
        self.layer = layer

    def reset(self, t_s: float, state: Any) -> None:
        self.inner.reset(t_s, state)

    def step(self, t_s: float, state: Any) -> ControllerOutput:
        out = self.inner.step(t_s, state)
        signals = dict(out.signals or {})
        signals.update(self.layer.signals())
        return ControllerOutput(tau_nm=out.tau_nm, signals=signals)

    def summary(self) -> dict[str, Any]:
        inner = getattr(self.inner, "summary", None)
        out = dict(inner() or {}) if callable(inner) else {}
        out["hardware"] = self.layer.summary()
        return out

    def __getattr__(self, name: str) -> Any:  # anything else the user's controller offers
        if name in ("inner", "layer"):
            raise AttributeError(name)
        return getattr(self.inner, name)


class HardwareLayer:
    """One trial's hardware: the draw, the controller's robot, sensor, actuator, model copy."""

    def __init__(self, spec: HardwareSpec, robot: RobotModel, control_dt_s: float,
                 physics_dt_s: float):
        self.spec = spec
        self.robot = robot
        rng_draw, rng_sensor, rng_actuator = streams(spec.seed)
        self.draw = draw_parameters(spec, rng_draw)
        self.controller_robot = controller_robot(robot, spec, self.draw)
        s, a = spec.sensing, spec.actuation
        self.sensor = Sensor(s, robot.nq, robot.nv, rng_sensor) if s.enabled else None
        names = robot.joint_names
        self.friction_mask = np.array([not a.friction_joints or any(p in n for p in a.friction_joints)
                                       for n in names], dtype=bool)
        substeps = int(round(control_dt_s / physics_dt_s))
        self.actuator = (Actuator(a, robot, substeps, physics_dt_s, rng_actuator, self.friction_mask)
                         if a.enabled else None)
        self.ground_friction: float | None = None

    def attach(self, sim: Any) -> None:
        """Give ``sim`` its actuator and, if friction or the floor change, its own copy of
        the MuJoCo model (call before ``sim.reset``)."""
        sim.actuator = self.actuator
        a = self.spec.actuation
        if not (a.changes_model or self.draw.ground_friction_offset is not None):
            return
        model = copy.copy(sim.model)
        if a.changes_model:
            dofs = np.asarray(self.robot.mj_dof_index)[self.friction_mask]
            model.dof_frictionloss[dofs] += a.coulomb_nm
            model.dof_damping[dofs] += a.viscous_nms
        offset = self.draw.ground_friction_offset
        if offset is not None:
            ground = np.flatnonzero(sim._is_ground)
            feet = np.flatnonzero(sim._slot_of_geom >= 0)
            base = self.spec.ground.friction
            if base is None:  # only a spread: around the robot's own floor friction
                base = float(model.geom_friction[ground, 0].max())
            mu = max(MIN_GROUND_FRICTION, base + offset)
            self.ground_friction = mu
            model.geom_friction[np.concatenate([ground, feet]), 0] = mu
        sim.model = model
        sim.data = mujoco.MjData(model)

    def wrap(self, controller: Any) -> HardwareController:
        return HardwareController(controller, self)

    def signals(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.actuator is not None:
            out["hardware/tau_applied_nm"] = self.actuator.applied_last_tick
            if self.actuator._use_band:
                out["hardware/tau_stiction_loss_nm"] = self.actuator.lost_last_tick
        if self.sensor is not None:
            out["hardware/base_position_error_m"] = self.sensor.position_error_m
            out["hardware/joint_velocity_error_rms"] = self.sensor.velocity_error_rms
        return out

    def summary(self) -> dict[str, Any]:
        d = self.draw.to_dict()
        d["ground_friction"] = self.ground_friction
        d["seed"] = self.spec.seed
        d["preset"] = self.spec.preset
        d["controller_mass_kg"] = self.controller_robot.total_mass_kg
        return d


def build_hardware(spec: HardwareSpec | None, robot: RobotModel, control_dt_s: float,
                   physics_dt_s: float) -> HardwareLayer | None:
    """The trial's hardware layer; None when ``hardware:`` is absent or switches nothing on."""
    if spec is None or not spec.enabled:
        return None
    return HardwareLayer(spec, robot, control_dt_s, physics_dt_s)
