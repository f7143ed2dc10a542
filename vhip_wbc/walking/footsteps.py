"""Straight-line footstep plan (thesis 2-2-2 "Footstep Planning", Table 6-1).

The robot starts in double support with its feet side by side. The left foot swings
first, so single support ``k`` (counted from 0) stands on the right foot for even ``k``
(the thesis pushes in a right-foot single support). Step ``k`` puts the swing foot at
``x = x_start + (k + 1) · step_length`` on its own side, ``± step_width / 2`` from the
walking line: the *step length* is the forward distance between successive footholds
(IHMC's convention), so after the first step each foot travels twice the step length.
Feet stay flat and aligned with the heading (+x).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEFT, RIGHT = 0, 1


@dataclass(frozen=True)
class Footstep:
    """One foothold: ``side`` (0 left, 1 right) and the foot frame's position (world, m)."""

    side: int
    position_in_world_m: np.ndarray


@dataclass(frozen=True)
class FootstepPlan:
    """Initial foot positions and the ``steps`` footholds, in order.

    ``stance_side(k)`` and ``swing_side(k)`` give the feet of single support ``k``;
    ``stance_position(k)`` where the stance foot stands, ``liftoff_position(k)`` where the
    swing foot leaves from, ``steps[k]`` where it lands.
    """

    initial_in_world_m: tuple[np.ndarray, np.ndarray]
    steps: tuple[Footstep, ...]

    @property
    def n_steps(self) -> int:
        return len(self.steps)

    @staticmethod
    def swing_side(k: int) -> int:
        return LEFT if k % 2 == 0 else RIGHT

    @staticmethod
    def stance_side(k: int) -> int:
        return RIGHT if k % 2 == 0 else LEFT

    def stance_position(self, k: int) -> np.ndarray:
        """Stance foot of single support ``k``: the initial foot or step ``k − 1``."""
        return self.steps[k - 1].position_in_world_m if k >= 1 else self.initial_in_world_m[RIGHT]

    def liftoff_position(self, k: int) -> np.ndarray:
        """Where the swing foot of single support ``k`` stands before it lifts off."""
        return self.steps[k - 2].position_in_world_m if k >= 2 else self.initial_in_world_m[LEFT if k == 0 else RIGHT]

    def final_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right foot positions after the last step."""
        feet = [self.initial_in_world_m[LEFT], self.initial_in_world_m[RIGHT]]
        for s in self.steps:
            feet[s.side] = s.position_in_world_m
        return feet[LEFT], feet[RIGHT]


def straight_line_plan(
    left_foot_in_world_m: np.ndarray,
    right_foot_in_world_m: np.ndarray,
    steps: int,
    step_length_m: float,
    step_width_m: float,
) -> FootstepPlan:
    """``steps`` footholds along +x from feet side by side (see the module docstring)."""
    left = np.asarray(left_foot_in_world_m, float).copy()
    right = np.asarray(right_foot_in_world_m, float).copy()
    mid = 0.5 * (left + right)
    out = []
    for k in range(steps):
        side = FootstepPlan.swing_side(k)
        p = mid.copy()
        p[0] += (k + 1) * step_length_m
        p[1] += 0.5 * step_width_m if side == LEFT else -0.5 * step_width_m
        p[2] = (left if side == LEFT else right)[2]
        out.append(Footstep(side, p))
    return FootstepPlan((left, right), tuple(out))
