"""Fig. 6-6 / 6-7: the walking polars side by side, vertical motion's actions on radial lines.

    python experiments/walking/fig_6_6.py [POLAR_DIR ...] [--out experiments/walking/fig_6-6.png]

Each POLAR_DIR is a finished walking search (results.json); the default is every
``polar5_*`` folder next to this script. One panel per folder, titled with its push
fraction Δ and CMP allowance, all on the same radial scale; the radial lines are coloured
by the first action of vertical motion's largest recovered trial per direction (green
positive alignment, orange prepare, grey none), as the thesis colours Fig. 6-6.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from vhip_wbc.recording.polar import draw_polar, save_figure  # noqa: E402

HERE = Path(__file__).parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("polars", nargs="*", type=Path)
    ap.add_argument("--out", type=Path, default=HERE / "fig_6-6.png")
    args = ap.parse_args(argv)
    dirs = args.polars or sorted(p for p in HERE.glob("polar5_*") if (p / "results.json").exists())
    docs = []
    for d in dirs:
        doc = json.loads((d / "results.json").read_text())
        over = dict(o.split("=", 1) for o in doc["search"].get("overrides", []))
        docs.append((float(over.get("walking.cmp_outside_polygon_m", 0.0)),
                     float(over.get("push.support_fraction", 0.0)), doc["results"]))
    docs.sort(key=lambda x: (x[0], x[1]))
    top = max((r["max_normalized_impulse"] or 0.0) for *_, res in docs for r in res)
    n = len(docs)
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig = plt.figure(figsize=(5.2 * cols, 5.2 * rows))
    for k, (cmp, delta, res) in enumerate(docs):
        ax = fig.add_subplot(rows, cols, k + 1, projection="polar")
        draw_polar(ax, res, title=f"Δ_push,SS = {delta:g}, r_cmp,d up to {cmp:g} m outside", legend=k == 0)
        ax.set_rmax(1.05 * top)
    fig.suptitle("walking, right stance foot: max recoverable i (m/s); 0° = push from behind", fontsize=10)
    fig.tight_layout()
    save_figure(fig, args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
