"""Per-tick trace of one standing trial: the quantities that decide the boundary.

Prints, every ``--every`` seconds in the window, the ICP's signed distance to the polygon,
the desired vs measured CoP, the desired CMP, k̇ desired vs achieved, the predictive
trigger's margin and decision against the thesis's threshold law (saturated CoP and
|ξ_e| > ξ_e,min), the height phase, foot tilt/slip, and the result's events and cause.

    PYTHONPATH=$PWD python experiments/combined/trace.py --set controller.type=vertical_motion \
        --set controller.trigger=predictive --set push.normalized_impulse=0.35
"""

from __future__ import annotations

import argparse

import numpy as np

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, load_scenario_mapping, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/valkyrie_rear_default.yaml")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--t0", type=float, default=0.99)
    ap.add_argument("--t1", type=float, default=1.8)
    ap.add_argument("--every", type=float, default=0.02)
    ap.add_argument("--axis", type=int, default=0, help="0: x (CoP, CMP, k̇ columns), 1: y")
    a = ap.parse_args()
    mapping = load_scenario_mapping(a.scenario, a.overrides)
    trial = assemble(parse_scenario(mapping, source=a.scenario))
    run = simulate(trial)
    rec, res = run.recorder, run.result
    ctrl = trial.controller
    t = rec.trimmed("t")
    s = rec.signal
    law = getattr(ctrl, "height_law", None)
    xi_min = getattr(getattr(law, "params", None), "icp_error_min_m", np.nan)
    sat, err = s("cop/saturated"), s("icp/error")
    thr = (sat.astype(bool) & (err > xi_min)) if sat is not None else None
    tm, tf = s("trigger/margin"), s("trigger/fire")
    cmp_d, kd, ka = s("cmp/desired"), s("momentum/kdot_desired"), s("momentum/kdot_achieved")
    phase, copd = s("height/phase"), s("cop/desired")
    copm, icpm = rec.trimmed("cop_measured"), rec.trimmed("polygon_margin")
    tilt, slip = rec.trimmed("foot_tilt"), rec.trimmed("foot_slip")
    com = rec.trimmed("com")
    print({k: res.get(k) for k in ("recovered", "reason", "cause", "bang_up_s", "events")})
    if thr is not None:
        first_thr = t[thr.argmax()] if thr.any() else None
        first_tr = t[np.argmax(tf > 0)] if tf is not None and (tf > 0).any() else None
        print(f"threshold law first true at {first_thr}; predictive fire first at {first_tr}")
    ax = a.axis
    hdr = ("t", "icp_in_mm", "copd", "copm", "cmpd_x", "cmpd_y", "kd_xy", "ka_xy", "trig_m",
           "trig", "thr", "ph", "z", "tilt_deg", "slip_mm")
    print(" ".join(f"{h:>9}" for h in hdr))
    step = max(1, round(a.every / float(t[1] - t[0])))
    for i in range(0, len(t), step):
        if not a.t0 <= t[i] <= a.t1:
            continue
        row = [t[i], icpm[i] * 1e3, copd[i, ax], copm[i, ax],
               cmp_d[i, 0] if cmp_d is not None else np.nan,
               cmp_d[i, 1] if cmp_d is not None else np.nan]
        kdx = f"{kd[i, 0]:.0f},{kd[i, 1]:.0f}" if kd is not None else "-"
        kax = f"{ka[i, 0]:.0f},{ka[i, 1]:.0f}"
        cells = [f"{v:9.3f}" for v in row] + [f"{kdx:>9}", f"{kax:>9}"]
        cells += [f"{tm[i]:9.3f}" if tm is not None else f"{'-':>9}",
                  f"{int(tf[i]) if tf is not None else -1:9d}",
                  f"{int(thr[i]) if thr is not None else -1:9d}",
                  f"{int(phase[i]):9d}", f"{com[i, 2]:9.4f}",
                  f"{np.degrees(tilt[i]):9.2f}", f"{slip[i] * 1e3:9.2f}"]
        print(" ".join(cells))


if __name__ == "__main__":
    main()
