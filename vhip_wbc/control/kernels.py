"""Compiled kernels of the tick, imported on first use (numba's import and cache load cost
≈ 0.5 s, which commands that never simulate — a search's parent process, plots, replays
— do not pay). The kernels themselves and why they give numpy's numbers bit for bit:
:mod:`vhip_wbc.control._kernels_impl`."""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:
    from vhip_wbc.control import _kernels_impl

    try:
        value = getattr(_kernels_impl, name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value  # later look-ups are plain attribute reads
    return value
