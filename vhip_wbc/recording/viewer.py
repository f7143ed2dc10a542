"""Whether a Rerun viewer window can be opened here, and what to do when it cannot.

Cheap to import (no rerun, no numpy): the CLI checks it before reading any log.
"""

from __future__ import annotations

import os
import sys

from vhip_wbc.exceptions import InputError

#: What to do without a screen, for the error messages.
HEADLESS_HINT = ("write the recording with --save OUT.rrd and open it with `rerun OUT.rrd` on a machine "
                 "with a screen, or send it to a viewer running elsewhere with --connect URL")


def check_viewer_available() -> None:
    """InputError at once if no viewer window can be opened here (Linux without a display).

    Cheap (no rerun import), so `vhip-wbc replay` fails in a fraction of a second
    instead of after reading the logs and timing out on the viewer connection.
    """
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError(f"no display to open a Rerun viewer on (DISPLAY and WAYLAND_DISPLAY are unset): "
                         f"{HEADLESS_HINT}")
