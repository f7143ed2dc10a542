"""Parsing of ``--directions`` and ``--controllers``.

Directions are push directions in degrees, 0° = push from behind, 90° = from the right,
180° = frontal, 270° = from the left (the CLI's convention). The syntax is a comma-separated list
whose items are either a number (``90``) or a half-open range ``start:stop:step``
(``0:360:5`` → 0, 5, …, 355; ``stop`` is excluded as in Python's ``range``).
"""

from __future__ import annotations

import math

from vhip_wbc.exceptions import SearchInputError

#: Controllers a search may compare (``controller.type`` in a scenario).
#: the thesis's two controllers (the default of ``--controllers``)
KNOWN_CONTROLLERS = ("default", "vertical_motion")

_MAX_DIRECTIONS = 3600


def _number(text: str, source: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise SearchInputError(
            f"expected a number of degrees, got {text!r} "
            "(use a list '0,90,180' or a range 'start:stop:step' such as '0:360:5')",
            source=source,
        ) from None
    if not math.isfinite(value):
        raise SearchInputError(f"expected a finite number of degrees, got {text!r}", source=source)
    return value


def parse_directions(text: str, *, source: str = "--directions") -> tuple[float, ...]:
    """Parse ``'0,90,180'``, ``'0:360:5'`` or a mix (``'0:180:45,270'``) into degrees.

    Every direction must lie in [0, 360) and appear once; the order given is kept.
    Raises :class:`SearchInputError` on anything else.
    """
    items = [item.strip() for item in str(text).split(",")]
    if not any(items):
        raise SearchInputError("expected at least one direction, e.g. '0,90,180' or '0:360:5'",
                               source=source)
    out: list[float] = []
    for item in items:
        if not item:
            raise SearchInputError(f"empty item in {text!r}", source=source)
        if ":" in item:
            parts = item.split(":")
            if len(parts) != 3:
                raise SearchInputError(
                    f"a range is 'start:stop:step' (e.g. '0:360:5'), got {item!r}", source=source)
            start, stop, step = (_number(p.strip(), source) for p in parts)
            if step <= 0:
                raise SearchInputError(f"range step must be > 0 degrees, got {item!r}",
                                       source=source)
            count = math.ceil((stop - start) / step - 1e-9)
            if count <= 0:
                raise SearchInputError(f"range {item!r} is empty (stop must exceed start)",
                                       source=source)
            if count > _MAX_DIRECTIONS:
                raise SearchInputError(f"range {item!r} gives {count} directions "
                                       f"(at most {_MAX_DIRECTIONS})", source=source)
            out.extend(round(start + k * step, 9) for k in range(count))
        else:
            out.append(round(_number(item, source), 9))
    for value in out:
        if not 0.0 <= value < 360.0:
            raise SearchInputError(f"direction {value:g} deg is outside [0, 360)", source=source)
    seen: set[float] = set()
    for value in out:
        if value in seen:
            raise SearchInputError(f"direction {value:g} deg is given twice", source=source)
        seen.add(value)
    return tuple(out)


def parse_controllers(text: str, *, source: str = "--controllers") -> tuple[str, ...]:
    """Parse ``'default,vertical_motion'``: registered controller names or
    ``package.module:factory`` plug-ins (resolved, with their parameters checked, when the
    search validates its scenario variants)."""
    names = [name.strip() for name in str(text).split(",")]
    if not all(names):
        raise SearchInputError(f"expected a comma-separated list of controllers, e.g. "
                               f"{','.join(KNOWN_CONTROLLERS)}, got {text!r}", source=source)
    from vhip_wbc.registry import controller_names

    known = controller_names()
    for name in names:
        if any(ch.isspace() for ch in name):
            raise SearchInputError(f"a controller name has no spaces, got {name!r}", source=source)
        if ":" not in name and name not in known:
            raise SearchInputError(f"unknown controller {name!r}; expected one of {', '.join(known)} "
                                   "or a plug-in 'package.module:factory'", source=source)
    if len(set(names)) != len(names):
        raise SearchInputError(f"a controller is given twice in {text!r}", source=source)
    return tuple(names)
