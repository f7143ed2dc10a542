"""What a trial asks for, as frozen dataclasses: pushes, initial states, the walking plan.

These are plain data (SI units, no YAML, no physics): the scenario layer builds them from
YAML files, the simulation and the controllers consume them. Keeping them here lets the
layers below the scenario files use them without importing the YAML layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class BallPushSpec:
    """``push.kind: ball``: a medicine ball on a rope hitting a plate on the chest (5-2-3).

    The rope (pivot to ball centre, ``rope_m``) hangs so that at its dead point the ball's
    surface is ``gap_m`` short of the plate; the ball is held at the horizontal distance
    ``release_offset_m`` from the dead point (l_ball, Eq. 5-11) until ``release_s``, then
    swings in the vertical plane of ``direction_deg``. ``contact_timeconst_s`` and
    ``contact_dampratio`` are the ball geom's MuJoCo ``solref`` (a padded ball); see
    :mod:`vhip_wbc.sim.ball`.
    """

    mass_kg: float
    rope_m: float
    release_offset_m: float
    direction_deg: float
    radius_m: float = 0.17
    gap_m: float = 0.0
    release_s: float = 0.0
    contact_timeconst_s: float = 0.02
    contact_dampratio: float = 1.0


@dataclass(frozen=True)
class PushSpec:
    """A push. ``kind`` ``"force"``: a constant horizontal force at the robot's chest push
    point (thesis 5-2-1); ``"ball"``: a pendulum (:class:`BallPushSpec`; then ``impulse_ns``
    is the nominal Eq. (5-12) momentum, ``start_s`` the release and ``duration_s`` the window
    from the release to the end of the expected contact); any other kind names a
    perturbation plug-in, whose own keys are in ``params``.

    Exactly one of ``normalized_impulse`` (m/s, Eq. 5-7), ``impulse_ns`` or ``force_n``
    is given for a force push; :meth:`force_magnitude_n` resolves it for a robot of mass
    ``mass_kg``.
    """

    direction_deg: float
    duration_s: float = 0.15
    start_s: float = 1.0
    normalized_impulse: float | None = None
    impulse_ns: float | None = None
    force_n: float | None = None
    step: int | None = None
    support_fraction: float | None = None
    kind: str = "force"
    ball: BallPushSpec | None = None
    params: tuple[tuple[str, object], ...] = ()

    def force_magnitude_n(self, mass_kg: float) -> float:
        if self.force_n is not None:
            return self.force_n
        if self.impulse_ns is not None:
            return self.impulse_ns / self.duration_s
        assert self.normalized_impulse is not None
        return self.normalized_impulse * mass_kg / self.duration_s

    def force_in_heading_frame(self, mass_kg: float) -> tuple[float, float, float]:
        """Force vector (N) in the robot's heading frame: 0° pushes along +x (from behind),
        90° along +y (from the robot's right side)."""
        f = self.force_magnitude_n(mass_kg)
        a = math.radians(self.direction_deg)
        return (f * math.cos(a), f * math.sin(a), 0.0)


@dataclass(frozen=True)
class InitialStateSpec:
    """``initial:``: a whole-body initial state solved by :mod:`vhip_wbc.sim.initial_state`.

    ``com_velocity_mps`` (x, y[, z]) world CoM velocity with both feet at rest;
    ``com_offset_m`` (x, y) CoM shift from the nominal posture with the feet in place;
    ``com_height_m`` the initial CoM height, which also becomes the controller's z0.
    """

    com_velocity_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    com_offset_m: tuple[float, float] = (0.0, 0.0)
    com_height_m: float | None = None


@dataclass(frozen=True)
class WalkingSpec:
    """``motion: walking`` parameters (thesis Table 6-1 defaults, section 6-3-1).

    ``com_height_m`` None: the walking controller plans it for kinematic reach.
    ``cmp_outside_polygon_m``: how far r_cmp,d may leave the support polygon (Fig. 6-7).
    ``phi_max_rad``/``delta_min_m``: the section 6-2-3 thresholds (φ in (−φ_max, φ_max)).
    ``height_profile``: ``reach`` (the CoM height follows the legs' reach through the
    step, vhip_wbc.walking.height_profile) or ``constant``.
    """

    steps: int = 10
    step_length_m: float = 0.5
    step_width_m: float = 0.25
    single_support_s: float = 0.6
    double_support_s: float = 0.25
    swing_height_m: float = 0.1
    com_height_m: float | None = None
    cmp_outside_polygon_m: float = 0.0
    phi_max_rad: float = 0.85
    delta_min_m: float = 0.04
    height_profile: str = "reach"

    #: fixed parts of the walking timeline (s), see vhip_wbc.walking.state_machine
    HOLD_S = 0.5
    INITIAL_TRANSFER_S = 1.0
    FINAL_TRANSFER_S = 1.0
    SETTLE_S = 1.0

    def single_start_s(self, k: int) -> float:
        return self.HOLD_S + self.INITIAL_TRANSFER_S + k * (self.single_support_s + self.double_support_s)

    def plan_end_s(self) -> float:
        return self.single_start_s(self.steps - 1) + self.single_support_s + self.FINAL_TRANSFER_S

    def steps_needed(self, pushed_step: int | None) -> int:
        """Steps a trial must complete to count as recovered (thesis 6-3-1): all of them
        unpushed; pushed in single support k, four more after the pushed one (k + 5)."""
        return self.steps if pushed_step is None else pushed_step + 5
