"""What the harness measures of the robot each tick, independently of the controller.

A Pinocchio pass of its own (the controller's model is the controller's business):
the CoM and its velocity, the feet's frames and the world positions of the contact
points, for the fall criteria, the ICP (Eq. 2-9) and the support polygon of every
controller alike.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from vhip_wbc.robot.model import RobotModel


class Observer:
    """``update(q, v)`` then read ``com_m``, ``com_vel_mps``, ``foot_pos_m`` (n_feet, 3),
    ``foot_rot`` (n_feet, 3, 3) and ``contact_points_m`` (P, 3), world frame."""

    def __init__(self, robot: RobotModel):
        self.model = robot.pin_model
        self.data = self.model.createData()
        self.feet = (robot.left_foot_frame, robot.right_foot_frame)
        counts = robot.contact_points_per_foot
        self.points_per_foot = tuple(int(c) for c in counts)
        self.slices = []
        start = 0
        for c in self.points_per_foot:
            self.slices.append(slice(start, start + c))
            start += c
        self.offsets = [np.asarray(o, dtype=float) for o in robot.contact_points_in_feet_m]
        n = len(self.feet)
        self.com_m = np.zeros(3)
        self.com_vel_mps = np.zeros(3)
        self.foot_pos_m = np.zeros((n, 3))
        self.foot_rot = np.zeros((n, 3, 3))
        self.contact_points_m = np.zeros((start, 3))

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        pin.centerOfMass(model, data, q, v, False)
        self.com_m[:] = data.com[0]
        self.com_vel_mps[:] = data.vcom[0]
        for i, fid in enumerate(self.feet):
            m = pin.updateFramePlacement(model, data, fid)
            self.foot_pos_m[i] = m.translation
            self.foot_rot[i] = m.rotation
            self.contact_points_m[self.slices[i]] = m.translation + self.offsets[i] @ m.rotation.T
