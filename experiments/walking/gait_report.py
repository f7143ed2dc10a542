"""Per-step gait numbers of a walking trial log (issue 17 item 1).

    python experiments/walking/gait_report.py RUN.mcap [--json]

Per single support k (with the double support after it): the footstep error of step k
(foot frame vs planned foothold at the start of single support k+1, or at the plan's
end), the stance foot's slip (horizontal travel of its origin from its touchdown, the start of
the double support before, to the end of the double support after), ticks with a clamped torque,
the peak |τ_d| of the stance knee and of any joint (N m), the stance knee angle range,
and the planned (QP) vs MuJoCo vertical force of the stance foot at the peak knee torque.
Planned footholds are rebuilt from the scenario (straight-line plan, Table 6-1).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from vhip_wbc.recording.mcap_log import read_trial_log
from vhip_wbc.spec import WalkingSpec


def report(path: Path) -> list[dict]:
    log = read_trial_log(path)
    scen = yaml.safe_load(log.metadata["scenario"])
    w = WalkingSpec(**{k: v for k, v in scen.get("walking", {}).items() if k in WalkingSpec.__dataclass_fields__})
    names = json.loads(log.metadata["joint_names"])
    t = log.time_s
    tq = log.channels["/torque"]
    wk = log.channels["/walking"]
    cont = log.channels["/contact"]
    qpos = log.channels["/state"]["qpos"]
    feet = [log.body_poses["left_foot"][0], log.body_poses["right_foot"][0]]  # (N, 3) positions
    knee = [names.index("left_knee_pitch"), names.index("right_knee_pitch")]
    n_pts = cont["points"].shape[1]
    half = n_pts // 2
    start = [feet[0][0, :2].copy(), feet[1][0, :2].copy()]
    x0 = 0.5 * (start[0][0] + start[1][0])
    ymid = 0.5 * (start[0][1] + start[1][1])
    rows = []
    for k in range(w.steps):
        t0 = w.single_start_s(k)
        t1 = w.single_start_s(k + 1) if k + 1 < w.steps else w.plan_end_s()
        sel = (t >= t0) & (t < t1)
        if not sel.any():
            break
        stance = 1 if k % 2 == 0 else 0
        swing = 1 - stance
        planned = np.array([x0 + (k + 1) * w.step_length_m,
                            ymid + (0.5 if swing == 0 else -0.5) * w.step_width_m])
        i_due = int(np.searchsorted(t, t1 - 1e-9))
        i_due = min(i_due, len(t) - 1)
        err = float(np.hypot(*(feet[swing][i_due, :2] - planned)))
        # slip: from the stance foot's touchdown (start of the double support before)
        on = (t >= t0 - (w.double_support_s if k > 0 else 0.0)) & (t < t1)
        sf = feet[stance][on, :2]
        slip = float(np.max(np.hypot(*(sf - sf[0]).T)))
        tau_d = tq["desired"][sel]
        kn = knee[stance]
        i_pk = int(np.argmax(np.abs(tau_d[:, kn])))
        pts = slice(0, half) if stance == 0 else slice(half, n_pts)
        fz_qp = float(cont["qp_forces"][sel][i_pk, pts, 2].sum())
        fz_mj = float(cont["mj_forces"][sel][i_pk, pts, 2].sum())
        kq = qpos[sel][:, 7 + kn]
        rows.append({
            "step": k, "stance": "LR"[stance],
            "footstep_error_mm": round(1e3 * err, 1),
            "stance_slip_mm": round(1e3 * slip, 1),
            "clamped_ticks": int(np.count_nonzero(tq["clamped"][sel])),
            "peak_knee_tau_nm": round(float(np.abs(tau_d[:, kn]).max()), 1),
            "peak_knee_at_ss_frac": round(float((t[sel][i_pk] - t0) / w.single_support_s), 2),
            "peak_tau_nm": round(float(np.abs(tau_d).max()), 1),
            "peak_joint": names[int(np.argmax(np.abs(tau_d).max(axis=0)))],
            "knee_rad": [round(float(kq.min()), 2), round(float(kq.max()), 2)],
            "fz_qp_mj_at_peak_n": [round(fz_qp), round(fz_mj)],
            "com_z_m": [round(float(log.channels["/com"]["position"][sel, 2].min()), 3),
                        round(float(log.channels["/com"]["position"][sel, 2].max()), 3)],
        })
    del wk
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = report(a.log)
    if a.json:
        json.dump(rows, sys.stdout, indent=1)
        return 0
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r[k]) for k in keys) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
