"""Polar plot of the maximum recoverable normalized impulse (thesis Fig. 5-1 style).

0° (push from behind) at the top, angles clockwise seen from above so that 90° (push from
the right) is on the right; radius = normalized impulse i (m/s). Default controller in
black, vertical motion in blue.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"default": {"color": "black", "label": "default"},
         "vertical_motion": {"color": "tab:blue", "label": "vertical motion"}}


def plot_polar(records: list[dict], path: Path, *, title: str = "") -> Path:
    """Write ``path`` (PNG) from result records; returns the path."""
    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    for c in controllers:
        pts = sorted((r["direction_deg"], r["max_normalized_impulse"]) for r in records
                     if r["controller"] == c and r["max_normalized_impulse"] is not None)
        if not pts:
            continue
        th = [math.radians(d) for d, _ in pts]
        rad = [i for _, i in pts]
        if len(pts) > 2:  # close the curve around the full circle
            th.append(th[0] + 2 * math.pi)
            rad.append(rad[0])
        style = STYLE.get(c, {"color": None, "label": c})
        ax.plot(th, rad, "-o", color=style["color"], label=style["label"], markersize=3,
                linewidth=1.2)
    ax.set_rlabel_position(135)
    ax.set_title(title or "max recoverable normalized impulse i (m/s); 0° = push from behind",
                 fontsize=9)
    ax.legend(loc="lower right", bbox_to_anchor=(1.12, -0.08), fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    from vhip_wbc.outputs import temp_path

    try:
        with temp_path(path) as tmp:  # a unique name in the same folder
            fig.savefig(tmp, dpi=120, format="png")
    finally:
        plt.close(fig)
    return path
