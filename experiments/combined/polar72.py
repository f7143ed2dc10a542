"""Pair-by-pair comparison of 72-direction polars against the committed `default` one.

    python experiments/combined/polar72.py REFERENCE_DIR[:CONTROLLER] LABEL=DIR[:CONTROLLER] ...

Prints a markdown table (one row per direction, the change against the reference in %),
the means, and the directions where a column is below the reference by more than one
bisection step (the bracket's width at convergence: max_impulse / 2^k ≤ resolution).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def load(spec: str) -> tuple[dict[float, dict], float]:
    folder, _, ctrl = spec.partition(":")
    doc = json.loads((Path(folder) / "results.json").read_text())
    spec_doc = json.loads((Path(folder) / "search.json").read_text())
    b = spec_doc["bracket"]
    step = b["max_normalized_impulse"] - b["min_normalized_impulse"]
    while step > b["resolution"]:
        step /= 2.0
    rows = {r["direction_deg"]: r for r in doc["results"] if not ctrl or r["controller"] == ctrl}
    return rows, step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference")
    ap.add_argument("runs", nargs="+", help="LABEL=DIR[:CONTROLLER]")
    a = ap.parse_args()
    ref, step = load(a.reference)
    cols = []
    for item in a.runs:
        label, spec = item.split("=", 1)
        cols.append((label, *load(spec)))
    dirs = sorted(ref)
    print("| direction (deg) | default | " + " | ".join(c[0] for c in cols) + " |")
    print("|---:|---:|" + "---:|" * len(cols))
    sums = [0.0] * (len(cols) + 1)
    below: dict[str, list[str]] = {c[0]: [] for c in cols}
    for d in dirs:
        r0 = ref[d]["max_normalized_impulse"]
        sums[0] += r0
        cells = []
        for k, (label, rows, _) in enumerate(cols):
            v = rows[d]["max_normalized_impulse"]
            sums[k + 1] += v
            cells.append(f"{v:.4f} ({100 * (v / r0 - 1):+.1f} %)")
            if v < r0 - step - 1e-9:
                below[label].append(f"{d:g}° ({v - r0:+.4f})")
        print(f"| {d:g} | {r0:.4f} | " + " | ".join(cells) + " |")
    n = len(dirs)
    m0 = sums[0] / n
    print(f"| mean of {n} | {m0:.4f} | " + " | ".join(
        f"{s / n:.4f} ({100 * (s / n / m0 - 1):+.1f} %)" for s in sums[1:]) + " |")
    print()
    print(f"One step = {step:.6f} m/s. Below the reference by more than one step:")
    for label, items in below.items():
        print(f"* {label}: {', '.join(items) if items else 'none'}")


if __name__ == "__main__":
    main()
