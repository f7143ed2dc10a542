"""Physical constants shared by every layer (SI units)."""

from __future__ import annotations

#: Standard gravity used throughout (m/s²): the thesis's value, MuJoCo's default magnitude.
GRAVITY_MPS2 = 9.81
