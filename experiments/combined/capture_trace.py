"""What limits a capture, tick by tick: the CMP against the polygon's edge, the angular momentum
asked / planned / delivered, the joints on a range stop or a torque limit, the ankles, the feet.

Columns (every ``--every`` s in the window; world x is the push's direction for a rear push):

* ``xi``, ``edge``: the ICP and the support polygon's front edge (max x of its vertices) [mm];
  ``marg``: the ICP's signed distance to the polygon (+ inside) [mm];
* ``cop``: MuJoCo's measured CoP x [mm]; ``cmp``: MuJoCo's CMP, c_x − c_z F_x / F_z from
  the floor's contact forces (the push is over after 1.15 s) [mm]; ``cmpd``: the desired one;
* ``k_y``: the centroidal angular momentum about world y from the recorded MuJoCo state
  through Pinocchio on a fresh data [N m s]; ``kdy a/p/m``: k̇_y asked, planned (A q̈ + Ȧ q̇,
  the QP's) and delivered (finite difference of k over the tick) [N m];
* ``z``, ``Fz``: the CoM height [m] and MuJoCo's total normal force [N]; ``lz a/p``: l̇_z
  asked / planned [N];
* ``ank``: the two ankle-pitch joints' planned torque against their limit [N m];
* ``res``: the QP's floating-base residual max |M q̈ + h − Jᵀ f|_base;
* ``tilt``/``slip``: the worst foot's [deg] / [mm];
* summary: ``icp_weighted_cmp_offset_mm``, MuJoCo's CMP−CoP offset weighted as the ICP
  feels it, ∫ ω e^{−ω(t − t0)} (cmp_x − cop_x) dt over the window (the constant offset with the
  same effect on ξ; thesis Eq. 3-37's effective offset), and the peak k_y;
* ``stops``: joints within 0.5° of a range limit (+ upper, − lower), ``tau``: joints whose
  planned torque is ≥ 99.9 % of the limit.

    PYTHONPATH=$PWD python experiments/combined/capture_trace.py --set robot=talos \\
        --set controller.type=combined --set push.normalized_impulse=0.4484375
"""

from __future__ import annotations

import json

import numpy as np
from trace_common import centroidal_angular_momentum, simulate_trial, trace_parser  # next to this script


def short(name: str) -> str:
    return name.replace("_joint", "").replace("leg_left_", "Ll").replace("leg_right_", "Lr") \
        .replace("arm_left_", "Al").replace("arm_right_", "Ar").replace("torso_", "T")


def main() -> None:
    ap = trace_parser(__doc__, t0=1.0)
    ap.add_argument("--ankles", default="leg_left_5_joint,leg_right_5_joint")
    ap.add_argument("--json", action="store_true", help="the summary only")
    a = ap.parse_args()
    trial, run = simulate_trial(a.scenario, a.overrides)
    rec, res, robot = run.recorder, run.result, trial.robot
    model = robot.pin_model
    t = rec.trimmed("t")
    n = len(t)
    dt = float(t[1] - t[0])
    k, kd_mj = centroidal_angular_momentum(trial, run)
    qj = np.stack([robot.q_pin(x)[7:] for x in rec.trimmed("qpos")])
    s = rec.signal
    com = rec.trimmed("com")
    icp, marg = rec.trimmed("icp"), rec.trimmed("polygon_margin")
    poly, pc = rec.trimmed("polygon"), rec.trimmed("polygon_count")
    f = rec.trimmed("mj_forces").sum(axis=1)
    cop = rec.trimmed("cop_measured")
    with np.errstate(divide="ignore", invalid="ignore"):
        cmp_x = com[:, 0] - com[:, 2] * f[:, 0] / f[:, 2]
    kd_a, kd_p = s("momentum/kdot_desired"), s("momentum/kdot_achieved")
    ld_a, ld_p = s("momentum/ldot_desired"), s("momentum/ldot_achieved")
    cmpd = s("cmp/desired")
    td = s("torque/desired")
    lim = np.asarray(robot.torque_limit_nm, float)
    names = list(robot.joint_names)
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    ank = [names.index(j) for j in a.ankles.split(",")]
    tol = np.radians(0.5)
    at_hi, at_lo = qj > hi - tol, qj < lo + tol
    sat = np.abs(td) >= 0.999 * lim
    edge = np.array([poly[i, :pc[i], 0].max() if pc[i] else np.nan for i in range(n)])
    out = {k_: res.get(k_) for k_ in ("recovered", "reason", "cause", "end_s")}
    out["events"] = res.get("events")
    win = (t >= a.t0) & (t <= a.t1)
    out["stop_s"] = {names[j]: [round(float(t[win & (at_hi[:, j] | at_lo[:, j])].min()), 3),
                                round(float((win & (at_hi[:, j] | at_lo[:, j])).sum() * dt), 3)]
                     for j in range(len(names)) if np.any(win & (at_hi[:, j] | at_lo[:, j]))}
    out["torque_limit_s"] = {names[j]: [round(float(t[win & sat[:, j]].min()), 3),
                                        round(float((win & sat[:, j]).sum() * dt), 3)]
                             for j in range(len(names)) if np.any(win & sat[:, j])}
    out["ankle_tau_max_frac"] = [round(float(np.abs(td[win, j]).max() / lim[j]), 3) for j in ank]
    out["cop_to_edge_min_mm"] = round(float(np.nanmin((edge - cop[:, 0])[win]) * 1e3), 1)
    out["icp_margin_min_mm"] = round(float(marg[win].min() * 1e3), 1)
    out["kdy_int_asked_planned_mj"] = [round(float(np.nansum(x[win]) * dt), 2)
                                       for x in (kd_a[:, 1], kd_p[:, 1], kd_mj[:, 1])]
    # the CMP's offset beyond the CoP weighted as the ICP feels it (LIP, ω at the nominal
    # height): the constant offset with the same effect on ξ, ∫ ω e^{−ω(t − t0)} δ dt
    # (the definition behind the thesis's effective flywheel offset, Eq. 3-37)
    omega = np.sqrt(9.81 / float(com[0, 2]))
    delta = np.nan_to_num(cmp_x - cop[:, 0])
    w = omega * np.exp(-omega * (t - a.t0)) * win
    out["icp_weighted_cmp_offset_mm"] = round(float((w * delta).sum() * dt * 1e3), 1)
    out["k_y_max_nms"] = round(float(k[win, 1].max()), 1)
    if a.json:
        print(json.dumps(out, indent=1, default=float))
        return
    for key, val in out.items():
        print(f"{key}: {val}")
    print(f"{'t':>6} {'xi':>6} {'edge':>5} {'marg':>6} {'cop':>5} {'cmp':>6} {'cmpd':>6} {'k_y':>6} "
          f"{'kdy a/p/m':>17} {'z':>6} {'Fz':>6} {'lz a/p':>11} {'ank':>13} {'res':>7} tilt slip  stops | tau")
    step = max(1, round(a.every / dt))
    for i in range(0, n, step):
        if not win[i]:
            continue
        st = [("+" if at_hi[i, j] else "-") + short(names[j]) for j in np.flatnonzero(at_hi[i] | at_lo[i])]
        ts = [short(names[j]) for j in np.flatnonzero(sat[i])]
        print(f"{t[i]:6.3f} {icp[i, 0] * 1e3:6.0f} {edge[i] * 1e3:5.0f} {marg[i] * 1e3:6.1f} {cop[i, 0] * 1e3:5.0f} "
              f"{cmp_x[i] * 1e3:6.0f} {cmpd[i, 0] * 1e3:6.0f} {k[i, 1]:6.1f} "
              f"{kd_a[i, 1]:5.0f}/{kd_p[i, 1]:5.0f}/{kd_mj[i, 1]:5.0f} {com[i, 2]:6.3f} {f[i, 2]:6.0f} "
              f"{ld_a[i, 2]:5.0f}/{ld_p[i, 2]:5.0f} {td[i, ank[0]]:6.0f}/{td[i, ank[1]]:4.0f}/{lim[ank[0]]:.0f} "
              f"{s('qp/base_residual')[i]:7.1e} {np.degrees(rec.trimmed('foot_tilt')[i]):4.1f} "
              f"{rec.trimmed('foot_slip')[i] * 1e3:4.1f}  {','.join(st) or '-'} | {','.join(ts) or '-'}")


if __name__ == "__main__":
    main()
