"""Issue 9 note: why atlas_scale overshoots z_max with z̈_c = 5.0, jerk 80 (rear push 0.25 m/s).

For each variant, one logged trial; from the log: the CoM state at the switch to BANG_DOWN,
the apex the switching condition predicted (z + ż²/(2 α z̈_c), Eq. 27), the apex a
jerk-limited ramp +z̈_c → −z̈_c followed by −z̈_c would give (ideal tracking), the apex
reached, and the largest lag of the achieved vertical acceleration (finite difference of
the CoM velocity) behind the desired one.

    python experiments/atlas/overshoot.py    # 4 trials, writes overshoot.json
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vhip_wbc.recording.trial_log import read_trial_recording
from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import run_trial

HERE = Path(__file__).parent
VARIANTS = {
    "thesis (z̈_c 5, jerk 80, α 0.4)": {},
    "jerk 400": {"jerk_max": 400.0},
    "α 0.2": {"alpha": 0.2},
    "z̈_c 2.4 (robot default)": {"zdd_c": 2.4},
}


def ideal_apex(z: float, zd: float, zdd: float, zdd_c: float, jerk: float) -> float:
    """Apex with z̈ ramping at −jerk from zdd down to −z̈_c, then held (exact integration)."""
    dt = 1e-5
    while zd > 0.0:
        zdd = max(zdd - jerk * dt, -zdd_c)
        zd += zdd * dt
        z += zd * dt
    return z


def main() -> None:
    out = {}
    for name, extra in VARIANTS.items():
        ctrl = {"type": "vertical_motion", "z_max_m": 1.17, "zdd_c": 5.0, **extra}
        sc = parse_scenario({"robot": "atlas_scale", "duration_s": 4.0, "controller": ctrl,
                             "push": {"direction_deg": 0, "normalized_impulse": 0.25,
                                      "duration_s": 0.15, "start_s": 1.0}})
        r = run_trial(sc, out_dir=HERE / "overshoot_logs", log=True,
                      log_name=f"overshoot_{len(out)}")
        log = read_trial_recording(Path(r.mcap))
        t = log.time_s
        z = log.channels["/com"]["position"][:, 2]
        zd = log.channels["/com"]["velocity"][:, 2]
        zdd_d = log.channels["/height"]["zdd_desired"]
        phase = log.channels["/height"]["phase"]
        zdd_a = np.gradient(zd, t)
        k = int(np.argmax(phase == 2)) if (phase == 2).any() else None
        row = {"recovered": r.recovered, "reason": r.reason, "max_com_height_m": float(z.max())}
        if k is not None:
            zdd_c = ctrl["zdd_c"]
            alpha = ctrl.get("alpha", 0.4)
            jerk = ctrl.get("jerk_max", 80.0)
            window = slice(int(np.argmax(phase == 1)), k + 150)
            row.update(
                switch_t_s=float(t[k]), switch_z_m=float(z[k]), switch_zd_mps=float(zd[k]),
                switch_zdd_desired=float(zdd_d[k]),
                predicted_apex_m=float(z[k] + zd[k] ** 2 / (2 * alpha * zdd_c)),
                ideal_tracking_apex_m=ideal_apex(float(z[k]), float(zd[k]), float(zdd_d[k]),
                                                 zdd_c, jerk),
                max_zdd_achieved=float(zdd_a[window].max()),
                max_zdd_error=float(np.abs(zdd_a[window] - zdd_d[window]).max()),
            )
        out[name] = row
        print(name, json.dumps(row), flush=True)
    (HERE / "overshoot.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
