"""MuJoCo side of a trial: physics steps, the push, contact forces, floor contacts.

Physics runs at ``physics_dt_s`` (default 1 ms, implicitfast): the feet touch the floor
through 5 mm spheres with MuJoCo's default contact softness (solref time constant
0.02 s), which needs a step of at most a tenth of that time constant to stay stiff and
stable; 1 ms also resolves the 0.15 s push and the 2 ms control period with two steps per
tick. The control torque is held constant over the tick (zero-order hold). The state
given to the controller is MuJoCo's own (perfect state estimation).
"""

from __future__ import annotations

import mujoco
import numpy as np

from vhip_wbc.robot.model import RobotModel


class Simulator:
    def __init__(self, robot: RobotModel, physics_dt_s: float, control_dt_s: float):
        self.robot = robot
        self.model = robot.mj_model
        self.model.opt.timestep = physics_dt_s
        self.data = mujoco.MjData(self.model)
        self.substeps = int(round(control_dt_s / physics_dt_s))
        self.ctrl_index = np.asarray(robot.ctrl_index, dtype=int)
        self.push_site = robot.mj_push_site_id
        self.push_body = int(self.model.site_bodyid[self.push_site])
        self.push_force_world = np.zeros(3)
        foot_geoms = np.concatenate(robot.mj_foot_geom_ids)
        self.sphere_slot = {int(g): k for k, g in enumerate(foot_geoms)}  # geom -> 0..7
        self.floor = robot.mj_floor_geom_id
        self._ft = np.zeros(6)
        self._torque = np.zeros(3)

    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def push_point_world(self) -> np.ndarray:
        return self.data.site_xpos[self.push_site].copy()

    def _apply_push(self) -> None:
        d = self.data
        d.xfrc_applied[self.push_body] = 0.0
        if not self.push_force_world.any():
            return
        # xfrc_applied acts at the body's CoM: move the force from the push point there
        arm = d.site_xpos[self.push_site] - d.xipos[self.push_body]
        d.xfrc_applied[self.push_body, :3] = self.push_force_world
        d.xfrc_applied[self.push_body, 3:] = np.cross(arm, self.push_force_world)

    def step(self, tau_nm: np.ndarray) -> None:
        """One control period: torques held over ``substeps`` physics steps."""
        self.data.ctrl[self.ctrl_index] = tau_nm
        for _ in range(self.substeps):
            self._apply_push()
            mujoco.mj_step(self.model, self.data)

    def contacts(self) -> tuple[np.ndarray, np.ndarray, bool, float]:
        """Floor contact forces on the 8 foot spheres (world, N), their positions, whether
        any other geom touches the floor, and the worst friction-cone ratio |f_t|/(μ f_n).
        """
        m, d = self.model, self.data
        forces = np.zeros((8, 3))
        points = np.full((8, 3), np.nan)
        other = False
        worst = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 != self.floor and g2 != self.floor:
                continue
            g = g2 if g1 == self.floor else g1
            slot = self.sphere_slot.get(g)
            if slot is None:
                if c.dist < 0.0:
                    other = True
                continue
            mujoco.mj_contactForce(m, d, i, self._ft)
            frame = c.frame.reshape(3, 3)
            f_world = frame.T @ self._ft[:3]  # force on geom2 from geom1
            if g1 != self.floor:
                f_world = -f_world
            forces[slot] += f_world
            points[slot] = c.pos
            fn = self._ft[0]
            if fn > 1e-9:
                worst = max(worst, float(np.hypot(self._ft[1], self._ft[2]) / (c.friction[0] * fn)))
        return forces, points, other, worst


def measured_cop(forces: np.ndarray, points: np.ndarray) -> np.ndarray:
    """CoP of the measured floor forces (world xy, m): Σ p_i f_z,i / Σ f_z,i (NaN if airborne)."""
    fz = forces[:, 2]
    total = fz.sum()
    if total <= 1e-6:
        return np.full(2, np.nan)
    ok = fz > 0
    return (points[ok, :2] * fz[ok, None]).sum(axis=0) / fz[ok].sum()
