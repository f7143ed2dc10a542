"""Per-tick posture trace of one standing trial: where the trunk, arms, hips and knees are
against their joint ranges, the pelvis and chest pitch, and what the controller asks.

Columns (every ``--every`` s in the window): t, CMP asked outside (1/0), CoM height, ICP
margin (mm, > 0 inside), pelvis and chest world pitch (deg, from MuJoCo's body rotations),
then for each joint of ``--joints`` its angle (deg) and its distance to the nearer range
limit (deg), and the joints at ≥ 99.9 % of their torque limit. The joint ranges are the
Pinocchio model's (the MJCF's).

    PYTHONPATH=$PWD python experiments/combined/posture_trace.py --set robot=talos \
        --set controller.type=combined --set push.normalized_impulse=0.425
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
from trace_common import pitch_deg, simulate_trial, trace_parser  # next to this script


def main() -> None:
    ap = trace_parser(__doc__)
    ap.add_argument("--joints", default="torso_2_joint,arm_left_1_joint,arm_left_4_joint,leg_left_3_joint,"
                                        "leg_left_4_joint,leg_left_5_joint")
    ap.add_argument("--json", action="store_true", help="print the summary only, as JSON")
    a = ap.parse_args()
    trial, run = simulate_trial(a.scenario, a.overrides)
    rec, res = run.recorder, run.result
    robot = trial.robot
    m = robot.mj_model
    d = mujoco.MjData(m)
    t = rec.trimmed("t")
    qpos = rec.trimmed("qpos")
    s = rec.signal
    names = list(robot.joint_names)
    sel = [names.index(j) for j in a.joints.split(",")]
    lo = robot.pin_model.lowerPositionLimit[7:]
    hi = robot.pin_model.upperPositionLimit[7:]
    pel = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.description.pelvis_body)
    chest = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.description.chest_body)
    on = s("cmp/outside")
    on = on.astype(bool) if on is not None else np.zeros(len(t), bool)
    td = s("torque/desired")
    lim = np.asarray(robot.torque_limit_nm)
    com, icpm = rec.trimmed("com"), rec.trimmed("polygon_margin")
    n = len(t)
    pp, cp = np.empty(n), np.empty(n)
    qj = np.stack([robot.q_pin(x)[7:] for x in qpos])
    for i in range(n):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        pp[i], cp[i] = pitch_deg(d.xmat[pel]), pitch_deg(d.xmat[chest])
    margin = np.degrees(np.minimum(qj - lo, hi - qj))
    summary = {k: res.get(k) for k in ("recovered", "reason", "cause", "end_s", "bang_up_s")}
    summary["events"] = res.get("events")
    summary["cmp_outside_s"] = float(on.sum() * (t[1] - t[0]))
    summary["pelvis_pitch_deg_range"] = [round(float(pp.min()), 1), round(float(pp.max()), 1)]
    summary["chest_pitch_deg_range"] = [round(float(cp.min()), 1), round(float(cp.max()), 1)]
    summary["com_z_min_m"] = round(float(com[:, 2].min()), 4)
    summary["range_deg"] = {names[j]: [round(float(np.degrees(lo[j])), 1), round(float(np.degrees(hi[j])), 1)]
                            for j in sel}
    if a.json:
        print(json.dumps(summary, indent=1, default=float))
        return
    for k, v in summary.items():
        print(f"{k}: {v}")
    short = [names[j].replace("_joint", "").replace("leg_", "L").replace("arm_", "A") for j in sel]
    hdr = ["t", "out", "z", "icp_mm", "pel_p", "chest_p"] + [f"{x}(q|mrg)" for x in short]
    print(" ".join(f"{h:>8}" for h in hdr), "tau_lim")
    step = max(1, round(a.every / float(t[1] - t[0])))
    for i in range(0, n, step):
        if not a.t0 <= t[i] <= a.t1:
            continue
        cells = [f"{t[i]:8.3f}", f"{int(on[i]):8d}", f"{com[i, 2]:8.4f}", f"{icpm[i] * 1e3:8.1f}",
                 f"{pp[i]:8.1f}", f"{cp[i]:8.1f}"]
        cells += [f"{np.degrees(qj[i, j]):5.0f}|{margin[i, j]:<4.0f}".rjust(max(8, len(h)))
                  for j, h in zip(sel, hdr[6:], strict=True)]
        sat = [names[j][:10] for j in np.flatnonzero(np.abs(td[i]) >= 0.999 * lim)] if td is not None else []
        print(" ".join(cells), ",".join(sat) or "-")


if __name__ == "__main__":
    main()
