"""Walking phases over time: initial hold and transfer, then single/double supports.

Timeline (s)::

    [0, hold)                     HOLD        both feet, CMP held (IcpPlan's first segment)
    [hold, hold + transfer)       TRANSFER    both feet, CMP to the first stance foot
    for k in 0..N−1, T = t_ss + t_ds, t_k = hold + transfer + k T:
      [t_k, t_k + t_ss)           SINGLE k    stance foot only, the other swings
      [t_k + t_ss, t_k + T)       DOUBLE k    both feet, CMP to foothold k  (k < N − 1)
    [t_{N−1} + t_ss, … + final)   FINAL       both feet, CMP to the final midpoint
    afterwards                    STAND

The walking controller switches contacts at these planned times; touchdown handling
(a late or early contact) is the controller's business.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from vhip_wbc.spec import WalkingSpec


class WalkPhase(enum.IntEnum):
    HOLD = 0
    TRANSFER = 1
    SINGLE = 2
    DOUBLE = 3
    FINAL = 4
    STAND = 5


@dataclass(frozen=True)
class WalkingTiming:
    """The timeline of a :class:`~vhip_wbc.spec.WalkingSpec` (durations in s): Table 6-1
    single/double support, plus the start and end transfers (the spec's constants)."""

    spec: WalkingSpec

    @property
    def steps(self) -> int:
        return self.spec.steps

    @property
    def single_support_s(self) -> float:
        return self.spec.single_support_s

    @property
    def double_support_s(self) -> float:
        return self.spec.double_support_s

    @property
    def hold_s(self) -> float:
        return self.spec.HOLD_S

    @property
    def initial_transfer_s(self) -> float:
        return self.spec.INITIAL_TRANSFER_S

    @property
    def final_transfer_s(self) -> float:
        return self.spec.FINAL_TRANSFER_S

    @property
    def step_period_s(self) -> float:
        return self.single_support_s + self.double_support_s

    def single_start_s(self, k: int) -> float:
        """Start of single support ``k``."""
        return self.spec.single_start_s(k)

    def single_end_s(self, k: int) -> float:
        return self.single_start_s(k) + self.single_support_s

    @property
    def walk_end_s(self) -> float:
        """End of the final transfer: the robot should be at rest after this."""
        return self.spec.plan_end_s()

    def phase_at(self, t_s: float) -> tuple[WalkPhase, int]:
        """(phase, step index) at time ``t_s``; the index is the last single support's."""
        if t_s < self.hold_s:
            return WalkPhase.HOLD, -1
        t = t_s - self.hold_s - self.initial_transfer_s
        if t < 0.0:
            return WalkPhase.TRANSFER, -1
        k = int(t // self.step_period_s)
        if k >= self.steps:
            k = self.steps - 1
        tau = t - k * self.step_period_s
        if tau < self.single_support_s:
            return WalkPhase.SINGLE, k
        if k < self.steps - 1:
            return WalkPhase.DOUBLE, k
        if t_s < self.walk_end_s:
            return WalkPhase.FINAL, k
        return WalkPhase.STAND, k
