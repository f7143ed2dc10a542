"""Single trials on a regular impulse grid: a monotonicity check the bisection cannot make.

The search's re-checks probe only below its answer and above ``--min-impulse``; this runs
every point ``--lo``, ``--lo + --step``, … ``--hi`` from t = 0 (no shared prefix) and prints
R (recovered) or F(reason) for each, then the whole line.

    PYTHONPATH=$PWD python experiments/combined/impulse_scan.py --set controller.trigger=predictive \
        [--set controller.z_max_m=1.001] [--lo 0.30 --hi 0.41 --step 0.005]
"""

from __future__ import annotations

import argparse

import numpy as np

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, load_scenario_mapping, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/valkyrie_rear_default.yaml")
    ap.add_argument("--controller", default="vertical_motion")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--lo", type=float, default=0.30)
    ap.add_argument("--hi", type=float, default=0.41)
    ap.add_argument("--step", type=float, default=0.005)
    a = ap.parse_args()
    out = []
    for i in np.arange(a.lo, a.hi + 0.5 * a.step, a.step):
        ov = [f"controller.type={a.controller}", f"push.normalized_impulse={i:.5f}"] + a.overrides
        res = simulate(assemble(parse_scenario(load_scenario_mapping(a.scenario, ov), source=a.scenario))).result
        out.append(f"{i:.4f}:" + ("R" if res["recovered"] else f"F({res.get('reason')})"))
        print(out[-1], flush=True)
    print(" ".join(out))


if __name__ == "__main__":
    main()
