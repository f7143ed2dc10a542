"""Every impulse of a search's bisection grid in a range, one trial each: is the outcome
monotone around a boundary? (a bisection probes only ~8 of the grid's points)

    PYTHONPATH=$PWD python experiments/combined/grid_scan.py --robot talos --direction 180 --k 40 55 \
        [--set controller.KEY=V ...]

Grid: lo + k (hi − lo) / 2^n with the brackets of the searches in experiments/combined/README.md
(Talos: 0.2-0.5 m/s, 64 steps; valkyrie_scale: 0-0.6 m/s, 128 steps). Talos trials use
scenarios/valkyrie_rear_default.yaml with robot=talos and controller.type=combined (the
robot file's keys apply); valkyrie_scale uses experiments/combined/scenarios/valkyrie_combined.yaml.
"""

from __future__ import annotations

import argparse
import json
import subprocess

GRIDS = {"talos": (0.2, 0.3 / 64), "valkyrie_scale": (0.0, 0.6 / 128)}
SCENARIOS = {
    "talos": ["scenarios/valkyrie_rear_default.yaml", "--set", "robot=talos", "--set", "controller.type=combined"],
    "valkyrie_scale": ["experiments/combined/scenarios/valkyrie_combined.yaml"],
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", choices=sorted(GRIDS), required=True)
    ap.add_argument("--direction", type=float, required=True)
    ap.add_argument("--k", type=int, nargs=2, required=True, metavar=("K0", "K1"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=V")
    a = ap.parse_args()
    lo, step = GRIDS[a.robot]
    for k in range(a.k[0], a.k[1] + 1):
        i = lo + k * step
        cmd = ["nice", "-n", "5", "vhip-wbc", "trial", *SCENARIOS[a.robot],
               "--set", f"push.direction_deg={a.direction}", "--set", f"push.normalized_impulse={i}",
               *[x for s in a.set for x in ("--set", s)], "--no-log", "--json"]
        r = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
        print(f"{i:.4f} {'recovered' if r['recovered'] else 'fell'} {r['reason']}", flush=True)


if __name__ == "__main__":
    main()
