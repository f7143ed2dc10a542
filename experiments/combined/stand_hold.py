"""Unpushed stand of predictive ``vertical_motion`` with and without the momentum hold.

Runs ``scenarios/valkyrie_stand.yaml`` (``--duration`` s) with ``trigger_momentum_weight`` 1.0
(the default) and 0 and prints, for each, the height law's busy flag, the hold's level
(``trigger/momentum_hold``), drift / slip / height, and the largest joint-position difference
between the two runs (the hold must never engage without a push).

    PYTHONPATH=$PWD python experiments/combined/stand_hold.py [--duration 4]
"""

from __future__ import annotations

import argparse

import numpy as np

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, load_scenario_mapping, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/valkyrie_stand.yaml")
    ap.add_argument("--duration", type=float, default=4.0)
    a = ap.parse_args()
    qpos = {}
    for w in (1.0, 0.0):
        ov = ["controller.type=vertical_motion", "controller.trigger=predictive",
              f"controller.trigger_momentum_weight={w}", f"duration_s={a.duration}"]
        run = simulate(assemble(parse_scenario(load_scenario_mapping(a.scenario, ov), source=a.scenario)))
        rec, res = run.recorder, run.result
        hold = rec.signal("trigger/momentum_hold") if w > 0.0 else np.zeros(1)
        qpos[w] = rec.trimmed("qpos")
        print(f"trigger_momentum_weight {w}: recovered {res['recovered']}, bang_up_s {res.get('bang_up_s')}, "
              f"busy max {int(np.nanmax(rec.signal('busy')))}, hold max {float(np.nanmax(hold))}, "
              f"drift {res['max_com_drift_m']:.3e} m, slip {res['max_foot_slip_m']:.3e} m, "
              f"max height {res['max_com_height_m']:.6f} m")
    print(f"max |qpos(1.0) - qpos(0)| over {a.duration} s: {np.abs(qpos[1.0] - qpos[0.0]).max():.2e}")


if __name__ == "__main__":
    main()
