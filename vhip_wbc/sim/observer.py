"""What the harness measures of the robot each tick, independently of the controller.

A Pinocchio pass of its own (the controller's model is the controller's business):
the CoM and its velocity, the feet's frames and the world positions of the contact
points, for the fall criteria, the ICP (Eq. 2-9) and the support polygon of every
controller alike.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from vhip_wbc.control import kernels
from vhip_wbc.control.data_views import require_live_data_views
from vhip_wbc.robot.model import RobotModel


class Observer:
    """``update(q, v)`` then read ``com_m``, ``com_vel_mps``, ``foot_pos_m`` (n_feet, 3),
    ``foot_rot`` (n_feet, 3, 3) and ``contact_points_m`` (P, 3), world frame."""

    def __init__(self, robot: RobotModel):
        require_live_data_views()  # the compiled read-out keeps views of self.data's buffers
        self.model = robot.pin_model
        self.data = self.model.createData()
        self.feet = (robot.left_foot_frame, robot.right_foot_frame)
        self.slices = tuple(robot.contact_point_slices)
        self.offsets = [np.asarray(f.contact_points_in_foot_m, dtype=float) for f in robot.description.feet]
        start = robot.n_contact_points
        n = len(self.feet)
        self.com_m = np.zeros(3)
        self.com_vel_mps = np.zeros(3)
        self.foot_pos_m = np.zeros((n, 3))
        self.foot_rot = np.zeros((n, 3, 3))
        self.contact_points_m = np.zeros((start, 3))
        self._offsets = np.concatenate(self.offsets).reshape(start, 3)
        self._starts = np.array([sl.start for sl in self.slices], dtype=np.int64)
        self._stops = np.array([sl.stop for sl in self.slices], dtype=np.int64)
        self._two_feet = n == 2
        self._table: np.ndarray | None = None  # kernels.observer_table's, built on the first update

    def _observer_table(self) -> np.ndarray:
        """The Data's CoM, CoM velocity and feet placements (views of its fixed buffers; the
        Data lives as long as the observer) and the observer's outputs, as one table."""
        data, (left, right) = self.data, self.feet
        of = data.oMf
        self._arrays = kernels.ArrayTable([
            of[left].rotation.T, of[left].translation, of[right].rotation.T, of[right].translation, data.com[0],
            self._offsets, self._starts, self._stops, data.vcom[0], self.com_m, self.com_vel_mps, self.foot_pos_m,
            self.foot_rot, self.contact_points_m])
        return self._arrays.table

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        model, data = self.model, self.data
        pin.centerOfMass(model, data, q, v, False)  # also the joints' placements (forward pass)
        if self._two_feet:  # compiled, read in place: the CoM, p, R and p + O Rᵀ per foot, numpy's numbers
            left, right = self.feet
            pin.updateFramePlacement(model, data, left)
            pin.updateFramePlacement(model, data, right)
            table = self._table
            if table is None:
                table = self._table = self._observer_table()
            kernels.observer_table(table)
            return
        self.com_m[:] = data.com[0]
        self.com_vel_mps[:] = data.vcom[0]
        for i, fid in enumerate(self.feet):
            m = pin.updateFramePlacement(model, data, fid)
            p, r = m.translation, m.rotation
            self.foot_pos_m[i] = p
            self.foot_rot[i] = r
            self.contact_points_m[self.slices[i]] = p + self.offsets[i] @ r.T
