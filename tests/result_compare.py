"""Bit-for-bit comparison of trial result dicts (the tests that run one trial two ways)."""

from __future__ import annotations

import math


def same(a, b) -> bool:
    """Equal, NaN equal to NaN (a recorded CoP without contact), recursively through dicts."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b
