"""Fall and recovery criteria of a standing trial.

A trial *falls* at the first control tick where any of these holds:

* ``pelvis_low``: the pelvis origin is below the robot's ``fall.pelvis_min_height_m``;
* ``body_contact``: a geom other than the feet's contact spheres touches the ground
  (knee, hand, pelvis, ...);
* ``foot_tipped``: a foot's sole normal is tilted more than ``foot_tilt_max_rad`` (15°)
  from vertical: the foot rotates about an edge instead of standing flat;
* ``foot_slipped``: a foot's origin moved more than ``foot_slip_max_m`` (5 cm)
  horizontally from where it started;
* ``controller_failure``: the QP failed or produced non-finite values.

A trial that does not fall is *recovered* if at its end the robot is at rest over its
feet: the ICP inside the support polygon and the CoM speed below ``settle_speed_mps``
(0.05 m/s). Otherwise its reason is ``not_settled``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FallCriteria:
    pelvis_min_height_m: float
    foot_tilt_max_rad: float = math.radians(15.0)
    foot_slip_max_m: float = 0.05
    settle_speed_mps: float = 0.05


def foot_tilt_rad(foot_rot: np.ndarray) -> float:
    """Angle between the foot's z axis and the world's vertical (rad)."""
    return float(math.acos(max(-1.0, min(1.0, foot_rot[2, 2]))))


def check_fall(
    criteria: FallCriteria,
    pelvis_z_m: float,
    body_contact: bool,
    foot_rot: np.ndarray,
    foot_slip_m: float,
) -> str | None:
    """The reason of a fall at this tick, or None."""
    if pelvis_z_m < criteria.pelvis_min_height_m:
        return "pelvis_low"
    if body_contact:
        return "body_contact"
    if max(foot_tilt_rad(foot_rot[0]), foot_tilt_rad(foot_rot[1])) > criteria.foot_tilt_max_rad:
        return "foot_tipped"
    if foot_slip_m > criteria.foot_slip_max_m:
        return "foot_slipped"
    return None
