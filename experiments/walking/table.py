"""Markdown table of the walking max-push polars (experiments/walking/polar_*/results.json).

Usage: python experiments/walking/table.py > experiments/walking/polars.md
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent


def main() -> None:
    runs = sorted(HERE.glob("polar_delta*/results.json"))
    print("| run | Δ_push,SS | r_cmp,d outside | direction (deg) | default i (m/s) "
          "| vertical motion i (m/s) | change (%) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for path in runs:
        data = json.loads(path.read_text())
        over = dict(o.split("=", 1) for o in data["search"]["overrides"])
        rows: dict[float, dict[str, float]] = {}
        for r in data["results"]:
            rows.setdefault(r["direction_deg"], {})[r["controller"]] = r["max_normalized_impulse"]
        for d, row in sorted(rows.items()):
            a, b = row.get("default"), row.get("vertical_motion")
            pct = f"{100 * (b - a) / a:+.0f}" if a and b is not None else "—"
            print(f"| {path.parent.name} | {over['push.support_fraction']} | "
                  f"{over['walking.cmp_outside_polygon_m']} | {d:g} | {a:.4f} | {b:.4f} | {pct} |")


if __name__ == "__main__":
    main()
