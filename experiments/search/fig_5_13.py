"""Fig. 5-13: measured gain of the vertical-motion controller against the VHIP theory.

The thesis (5-2-4) assumes the difference between the default and the vertical-motion
controller equals the difference between the LIP and the VHIP, and plots the measured
increase in recoverable push into the capture-velocity plot of Fig. 3-4 (dimensionless:
x' = x/z0, ẋ' = ẋ/√(g z0)). Here the default's recoverable normalized impulse i_d is
taken as the LIP's capture velocity, which fixes the effective distance x' of the base,
x' = i_d √(z0/g)/z0 (Eq. 2-8), and the vertical motion's i_vm is plotted at that x'.
Against it: the LIP line, the force-constrained capture velocity for the same z̈_c and
z_max (section 3-3, bang-bang) and the height-constrained bound x_cp,zmax (Eq. 3-17).

    python experiments/search/fig_5_13.py experiments/search/valkyrie_polar_5deg/results.json \
        [MORE_RESULTS.json ...]

Every controller other than ``default`` found in the files (e.g. a polar of ``combined``
or of vertical_motion with the predictive trigger, same robot and push) is drawn at the
default's x' of the first file, one colour per controller (the thesis drew one).
A controller name used in several files is told apart by its file's folder name.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vhip_wbc.pendulum import capture_position, lip_capture_point, zmax_bound  # noqa: E402

G = 9.81


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=Path)
    ap.add_argument("more", type=Path, nargs="*", help="more results.json files (other controllers)")
    ap.add_argument("--z0", type=float, default=1.0)
    ap.add_argument("--zmax", type=float, default=1.065)
    ap.add_argument("--zdd", type=float, default=2.4)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "fig_5-13.png")
    args = ap.parse_args()
    best: dict[tuple[float, str], float] = {}
    controllers: list[str] = []
    for k, path in enumerate([args.results, *args.more]):
        doc = json.loads(path.read_text())
        tag = ", ".join(o.removeprefix("controller.") for o in doc["search"].get("overrides", [])
                        if o.startswith("controller."))
        for r in doc["results"]:
            c = r["controller"]
            if c != "default" and k > 0 and tag:
                c = f"{c} ({tag})"  # e.g. vertical_motion (trigger=predictive)
            if c != "default" and k > 0 and c in controllers and (r["direction_deg"], c) in best:
                c = f"{c} ({path.parent.name})"
            if c == "default" and k > 0:
                continue  # the default of the first file fixes x'
            if r["max_normalized_impulse"] is not None:
                best[(r["direction_deg"], c)] = r["max_normalized_impulse"]
            if c != "default" and c not in controllers:
                controllers.append(c)
    z0 = args.z0
    # predicted velocity ratios (capture position ∝ ẋ0, so the ratio is one number each)
    lip = lip_capture_point(z0, 1.0)
    force_ratio = lip / capture_position(z0, args.zmax, args.zdd, 1.0)
    height_ratio = lip / zmax_bound(z0, args.zmax, 1.0)
    groups = {"rear (0°)": [0.0], "side (90°, 270°)": [90.0, 270.0], "front (180°)": [180.0]}
    rows = []  # (group, controller, i_default, i_controller)
    for name, dirs in groups.items():
        for c in controllers:
            pairs = [(best[(d, "default")], best[(d, c)]) for d in dirs
                     if (d, "default") in best and (d, c) in best]
            if pairs:
                rows.append((name, c, float(np.mean([p[0] for p in pairs])),
                             float(np.mean([p[1] for p in pairs]))))
    fig, ax = plt.subplots(figsize=(10, 4.5))
    xs = np.linspace(0.05, 0.2, 50)
    v_lip = xs * z0 / lip_capture_point(z0, 1.0) / math.sqrt(G * z0)  # dimensionless ẋ' for x'
    ax.plot(xs, v_lip, "k-", label="LIP (default)")
    ax.plot(xs, v_lip * force_ratio, "b--",
            label=f"force constrained, z̈'_c = {args.zdd / G:.3f}: +{100 * (force_ratio - 1):.1f} %")
    ax.plot(xs, v_lip * height_ratio, "r:", label=f"height bound x_cp,zmax: +{100 * (height_ratio - 1):.1f} %")
    markers = dict(zip(groups, "os^", strict=True))
    colours = dict(zip(controllers, ["tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown"],
                       strict=False))
    for name, c, i_d, i_v in rows:
        x = i_d * math.sqrt(z0 / G) / z0
        ax.plot([x, x], [i_d / math.sqrt(G * z0), i_v / math.sqrt(G * z0)], "c-", linewidth=0.8)
        ax.plot(x, i_v / math.sqrt(G * z0), markers[name], color=colours.get(c, "tab:gray"),
                label=f"{c}, {name}: {100 * (i_v / i_d - 1):+.1f} %")
    ax.set_xlabel("x' = x / z0 (distance of the base, from the default's limit)")
    ax.set_ylabel("ẋ' = ẋ / √(g z0) (recoverable velocity)")
    ax.set_title("Fig. 5-13: measured gain vs VHIP capture regions (valkyrie_scale)", fontsize=9)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=130)
    print(f"predicted: force-constrained +{100 * (force_ratio - 1):.2f} %, "
          f"height bound +{100 * (height_ratio - 1):.2f} %")
    for name, c, i_d, i_v in rows:
        print(f"measured {name}: default {i_d:.4f}, {c} {i_v:.4f} m/s: {100 * (i_v / i_d - 1):+.1f} %")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
