"""Markdown tables from search folders (results.json of `vhip-wbc search`).

    python experiments/combined/tables.py LABEL=DIR [LABEL=DIR ...] [--reference LABEL]

One row per direction, one column per label (a label per (folder, controller) pair; a
folder with several controllers gives LABEL/controller columns), the change against the
reference column in percent, and the first cause at the boundary of each.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+", help="LABEL=DIR")
    ap.add_argument("--reference", default=None)
    a = ap.parse_args()
    cols: dict[str, dict[float, dict]] = {}
    for item in a.runs:
        label, folder = item.split("=", 1)
        recs = json.loads((Path(folder) / "results.json").read_text())["results"]
        ctrls = {r["controller"] for r in recs}
        for r in recs:
            name = label if len(ctrls) == 1 else f"{label}/{r['controller']}"
            cols.setdefault(name, {})[r["direction_deg"]] = r
    names = list(cols)
    ref = a.reference or names[0]
    dirs = sorted({d for c in cols.values() for d in c})
    print("| direction (deg) | " + " | ".join(names) + " |")
    print("|---:|" + "---:|" * len(names))
    for d in dirs:
        cells = []
        base = cols[ref].get(d, {}).get("max_normalized_impulse")
        for n in names:
            r = cols[n].get(d)
            if r is None or r["max_normalized_impulse"] is None:
                cells.append("")
                continue
            i = r["max_normalized_impulse"]
            pct = "" if n == ref or not base else f" ({100 * (i - base) / base:+.1f} %)"
            cells.append(f"{i:.4f}{pct}")
        print(f"| {d:g} | " + " | ".join(cells) + " |")
    common = [d for d in dirs if all(d in c and c[d]["max_normalized_impulse"] for c in cols.values())]
    if common:
        means = []
        for n in names:
            means.append(sum(cols[n][d]["max_normalized_impulse"] for d in common) / len(common))
        mref = means[names.index(ref)]
        for label, group in (("rear (0)", (0.0,)), ("side (mean of 90, 270)", (90.0, 270.0)),
                             ("front (180)", (180.0,))):
            if all(d in common for d in group) and len(common) > len(group):
                vals = [sum(cols[n][d]["max_normalized_impulse"] for d in group) / len(group) for n in names]
                vref = vals[names.index(ref)]
                print(f"| {label} | " + " | ".join(
                    f"{v:.4f}" + ("" if n == ref else f" ({100 * (v - vref) / vref:+.1f} %)")
                    for n, v in zip(names, vals, strict=True)) + " |")
        print("| mean of " + ", ".join(f"{d:g}" for d in common) + " | " + " | ".join(
            f"{m:.4f}" + ("" if n == ref else f" ({100 * (m - mref) / mref:+.1f} %)")
            for n, m in zip(names, means, strict=True)) + " |")
    print()
    print("| direction (deg) | controller | first failed i (m/s) | first cause | ended by |")
    print("|---:|---|---:|---|---|")
    for n in names:
        for d in dirs:
            r = cols[n].get(d)
            if r is None:
                continue
            ev = r.get("boundary_failed_events") or {}
            c = r.get("boundary_failed_cause")
            at = "" if c is None or ev.get(c) is None else f" at {ev[c]:.3f} s"
            f = r.get("min_failed_normalized_impulse")
            print(f"| {d:g} | {n} | {'' if f is None else f'{f:.4f}'} | {c or ''}{at} | "
                  f"{r.get('boundary_failed_reason') or ''} |")


if __name__ == "__main__":
    main()
