"""VHIP theory of chapters 2-4 of van Hofslot (2019), pure numpy (no MuJoCo, no Pinocchio).

Conventions: SI units, g = 9.81 m/s² by default, ż0 = 0 unless an argument says
otherwise. Capture positions are positive distances behind the base for ẋ0 > 0
(chapter 3); chapter 4's trajectories use its coordinates (x0 < 0). Meaningless
arguments raise :class:`~vhip_wbc.exceptions.PendulumInputError` naming the argument.

Public API
----------
LIP (section 2-1-4, :mod:`.lip`)
    ``lip_capture_point`` (2-8), ``instantaneous_capture_point`` (2-9),
    ``icp_velocity`` (2-10), ``icp_at_time`` (2-11), ``lip_orbital_energy`` (2-7).
Capture regions (sections 3-1, 3-2, :mod:`.capture`)
    ``ballistic_touchdown`` (3-4 to 3-6), ``unilateral_capture_region`` (3-7),
    ``zmax_bound`` (3-17), ``impact_capture_point`` (3-21), ``zmin_bound`` (3-24),
    ``height_bounds`` -> :class:`HeightBounds`.
Force-constrained capture, bang-bang height law (section 3-3, :mod:`.bangbang`)
    ``bangbang_profile`` (3-29 to 3-31), ``capture_position`` (fast, cached),
    ``capture_position_search`` (integration + bisection, as the thesis),
    ``capture_velocity`` (inverse problem, Fig. 3-4 right).
Dimensionless forms and angular momentum (section 3-4)
    :mod:`.dimensionless` (3-32 to 3-36), :mod:`.flywheel` (3-37 to 3-39).
Orbital energy trajectories (2-20, chapter 4, :mod:`.orbital_energy`)
    ``vhip_orbital_energy`` (2-20), ``cubic_trajectory`` (4-1 to 4-8),
    ``height_constrained_trajectory`` (Algorithm 1),
    ``leg_length_constrained_trajectory`` (Algorithm 2, 4-12 to 4-17).
Arbitrary height profiles (:mod:`.height_profile`)
    ``profile_capture_gain``: x_cp/ẋ0 for any z(t) that ends at rest.
"""

from vhip_wbc.pendulum import dimensionless, flywheel
from vhip_wbc.pendulum.bangbang import (
    BangBangProfile,
    bangbang_profile,
    capture_position,
    capture_position_search,
    capture_velocity,
)
from vhip_wbc.pendulum.capture import (
    HeightBounds,
    ballistic_touchdown,
    height_bounds,
    impact_capture_point,
    unilateral_capture_region,
    zmax_bound,
    zmin_bound,
)
from vhip_wbc.pendulum.height_profile import profile_capture_gain
from vhip_wbc.pendulum.lip import (
    G_DEFAULT,
    icp_at_time,
    icp_velocity,
    instantaneous_capture_point,
    lip_capture_point,
    lip_orbital_energy,
)
from vhip_wbc.pendulum.orbital_energy import (
    CubicTrajectory,
    cubic_trajectory,
    height_constrained_trajectory,
    leg_length_constrained_trajectory,
    vhip_orbital_energy,
)

__all__ = [
    "G_DEFAULT",
    "BangBangProfile",
    "CubicTrajectory",
    "HeightBounds",
    "ballistic_touchdown",
    "bangbang_profile",
    "capture_position",
    "capture_position_search",
    "capture_velocity",
    "cubic_trajectory",
    "dimensionless",
    "flywheel",
    "height_bounds",
    "height_constrained_trajectory",
    "icp_at_time",
    "icp_velocity",
    "impact_capture_point",
    "instantaneous_capture_point",
    "leg_length_constrained_trajectory",
    "lip_capture_point",
    "lip_orbital_energy",
    "profile_capture_gain",
    "unilateral_capture_region",
    "vhip_orbital_energy",
    "zmax_bound",
    "zmin_bound",
]
