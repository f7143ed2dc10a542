"""Argument checks shared by the pendulum modules.

Every check raises :class:`~vhip_wbc.exceptions.PendulumInputError` whose message starts
with the argument's name, says what is allowed and what was given, e.g.
``"z_min: must be below z0 (1.0 m), got 1.2"``. The CLI rewrites the parameter names
into its flags (``z_min`` -> ``--zmin``).
"""

from __future__ import annotations

import math

from vhip_wbc.exceptions import PendulumInputError


def fmt(value: float) -> str:
    """As the user typed it for ordinary inputs: 1.0 -> '1.0', 1.065 -> '1.065'."""
    return repr(float(value))


def finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a finite number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise PendulumInputError(f"{name}: must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise PendulumInputError(f"{name}: must be a finite number, got {value!r}")
    return number


def positive(name: str, value: float, unit: str) -> float:
    """A finite, strictly positive quantity (height, velocity, acceleration, g)."""
    number = finite(name, value)
    if number <= 0.0:
        raise PendulumInputError(f"{name}: must be positive ({unit}), got {fmt(number)}")
    return number


def non_negative(name: str, value: float, unit: str) -> float:
    number = finite(name, value)
    if number < 0.0:
        raise PendulumInputError(f"{name}: must be zero or positive ({unit}), got {fmt(number)}")
    return number


def below(name: str, value: float, other_name: str, other: float, unit: str) -> float:
    number = finite(name, value)
    if not number < other:
        raise PendulumInputError(f"{name}: must be below {other_name} ({fmt(other)} {unit}), got {fmt(number)}")
    return number


def above(name: str, value: float, other_name: str, other: float, unit: str) -> float:
    number = finite(name, value)
    if not number > other:
        raise PendulumInputError(f"{name}: must be above {other_name} ({fmt(other)} {unit}), got {fmt(number)}")
    return number
