"""What the QP plans against what MuJoCo delivers, tick by tick, through one standing trial.

Invariants (independent of the controller's own bookkeeping):

* the QP's floating-base rows: ``qp/base_residual`` (max |M q̈ + h − Jᵀ f| on the base);
* the centroidal angular momentum k about the CoM (world) from MuJoCo's recorded state
  through Pinocchio on a fresh data (Eq. 2-15), its rate by finite difference over the tick,
  against the asked k̇_d and the QP's planned A q̈ + Ȧ q̇;
* the same rate from MuJoCo's floor contact forces, Σ (p − c) × f (the push's moment
  removed), which is what k̇ is in the world once the push is over;
* per-foot normal force and CoP, planned (``contact/qp_forces``) against MuJoCo's;
* which joint position limits (within 0.5°) and torque limits (≥ 99.9 %) bind, per window.

    PYTHONPATH=$PWD python experiments/combined/delivered.py \
        --scenario experiments/combined/scenarios/valkyrie_combined.yaml \
        --set push.direction_deg=180 --set push.normalized_impulse=0.37 [--every 0.02]
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
from trace_common import simulate_trial, trace_parser  # next to this script


def main() -> None:
    ap = trace_parser(__doc__, scenario="experiments/combined/scenarios/valkyrie_combined.yaml", t1=1.8, every=0.02)
    ap.add_argument("--json", action="store_true", help="print the summary as JSON only")
    a = ap.parse_args()
    trial, run = simulate_trial(a.scenario, a.overrides)
    rec, res = run.recorder, run.result
    robot = trial.robot
    model = robot.pin_model
    data = model.createData()
    t = rec.trimmed("t")
    n = len(t)
    dt = float(t[1] - t[0])
    qpos, qvel = rec.trimmed("qpos"), rec.trimmed("qvel")
    k = np.empty((n, 3))
    com = np.empty((n, 3))
    vs = np.empty((n, model.nv))
    a_ang = np.empty((n, 3, model.nv))  # angular rows of the centroidal map A(q)
    for i in range(n):
        q = robot.q_pin(qpos[i])
        v = robot.v_pin(qpos[i], qvel[i])
        pin.computeCentroidalMomentum(model, data, q, v)
        k[i] = data.hg.angular
        com[i] = data.com[0]
        vs[i] = v
        a_ang[i] = pin.computeCentroidalMap(model, data, q)[3:]
    # who supplies k̇: column j of A_ang times MuJoCo's acceleration of coordinate j
    acc = np.full_like(vs, np.nan)
    acc[:-1] = (vs[1:] - vs[:-1]) / (float(rec.trimmed("t")[1] - rec.trimmed("t")[0]))
    contrib = a_ang * acc[:, None, :]  # (n, 3, nv), N m
    kdot_mj = np.full((n, 3), np.nan)
    kdot_mj[:-1] = (k[1:] - k[:-1]) / dt
    s = rec.signal
    kd, kp = s("momentum/kdot_desired"), s("momentum/kdot_achieved")
    on = s("cmp/outside")
    on = on.astype(bool) if on is not None else np.zeros(n, bool)
    f_mj, p_mj = rec.trimmed("mj_forces"), rec.trimmed("contact_points")
    f_qp = s("contact/qp_forces")
    # contact moments about the CoM (MuJoCo's forces at MuJoCo's points)
    kdot_contact = np.einsum("tpi->ti", np.cross(p_mj - com[:, None, :], f_mj))
    push_f, push_p = rec.trimmed("push_force"), rec.trimmed("push_point")
    kdot_push = np.cross(push_p - com, push_f)
    foot = robot.contact_point_foot
    nf = int(foot.max()) + 1
    fz_mj = np.stack([f_mj[:, foot == j, 2].sum(1) for j in range(nf)], 1)
    fz_qp = np.stack([f_qp[:, foot == j, 2].sum(1) for j in range(nf)], 1)
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    qj = np.stack([robot.q_pin(x)[7:] for x in qpos])
    near = (qj < lo + np.radians(0.5)) | (qj > hi - np.radians(0.5))
    names = list(robot.joint_names)
    td = s("torque/desired")
    lim = np.asarray(robot.torque_limit_nm)
    at = np.abs(td) >= 0.999 * lim
    summary: dict = {k_: res.get(k_) for k_ in ("recovered", "reason", "cause", "bang_up_s")}
    summary["max_base_residual"] = float(np.nanmax(s("qp/base_residual")))
    if on.any() and kd is not None:
        m = on & np.isfinite(kdot_mj[:, 0])
        den = np.maximum((kd[m, :2] ** 2).sum(1), 1e-9)
        summary["cmp_outside_ticks"] = int(on.sum())
        summary["kdot_planned_over_asked_median"] = float(np.median((kp[m, :2] * kd[m, :2]).sum(1) / den))
        summary["kdot_mujoco_over_asked_median"] = float(np.median((kdot_mj[m, :2] * kd[m, :2]).sum(1) / den))
        first = np.flatnonzero(m)[:50]  # the first 0.1 s asked outside
        den1 = np.maximum((kd[first, :2] ** 2).sum(1), 1e-9)
        summary["kdot_planned_over_asked_first_0.1s_median"] = float(np.median(
            (kp[first, :2] * kd[first, :2]).sum(1) / den1))
        summary["kdot_mujoco_over_planned_median"] = float(np.median(
            (kdot_mj[m, :2] * kp[m, :2]).sum(1) / np.maximum((kp[m, :2] ** 2).sum(1), 1e-9)))
        summary["kdot_contact_minus_mujoco_rms"] = float(np.sqrt(np.mean(
            (kdot_contact[m, :2] + kdot_push[m, :2] - kdot_mj[m, :2]) ** 2)))
    if on.any():
        groups = {"base": list(range(6))}
        for j, name in enumerate(robot.joint_names):
            g = ("spine" if "spine" in name or "torso" in name else
                 "arms" if any(w in name for w in ("shoulder", "elbow", "wrist", "arm", "forearm")) else
                 "legs" if any(w in name for w in ("hip", "knee", "ankle", "leg")) else "other")
            groups.setdefault(g, []).append(6 + j)
        m = on & np.isfinite(acc[:, 0])
        summary["kdot_sources_mean_while_outside_Nm"] = {
            g: [round(float(np.mean(contrib[m][:, ax, idx].sum(-1))), 2) for ax in (0, 1)]
            for g, idx in groups.items()}
    sat = s("cop/saturated")
    if sat is not None and sat.astype(bool).any():
        ms = sat.astype(bool)
        ld = s("momentum/ldot_desired")[ms, :2]
        la = s("momentum/ldot_achieved")[ms, :2]
        summary["ldot_xy_planned_over_asked_median_cop_saturated"] = float(np.median(
            (la * ld).sum(1) / np.maximum((ld**2).sum(1), 1e-9)))
    summary["fz_planned_minus_mujoco_rms_N"] = [float(np.sqrt(np.mean((fz_qp[:, j] - fz_mj[:, j]) ** 2)))
                                                for j in range(nf)]
    per_joint = {names[j]: {"ticks": int(near[:, j].sum()), "first_s": float(t[np.argmax(near[:, j])])}
                 for j in range(len(names)) if near[:, j].any()}
    per_tau = {names[j]: {"ticks": int(at[:, j].sum()), "first_s": float(t[np.argmax(at[:, j])])}
               for j in range(len(names)) if at[:, j].any()}
    summary["joint_limits"] = per_joint
    summary["torque_limits"] = per_tau
    summary["events"] = res.get("events")
    if a.json:
        print(json.dumps(summary, indent=1, default=float))
        return
    for key, val in summary.items():
        print(f"{key}: {val}")
    hdr = ("t", "out", "kd_x", "kd_y", "kplan_x", "kplan_y", "kmj_x", "kmj_y", "kcon_x", "kcon_y",
           "fzL_qp", "fzL_mj", "fzR_qp", "fzR_mj", "jlim", "tlim")
    print(" ".join(f"{h:>7}" for h in hdr))
    step = max(1, round(a.every / dt))
    for i in range(0, n, step):
        if not a.t0 <= t[i] <= a.t1:
            continue
        kdi = kd[i] if kd is not None else np.full(3, np.nan)
        row = [t[i], float(on[i]), kdi[0], kdi[1], kp[i, 0], kp[i, 1], kdot_mj[i, 0], kdot_mj[i, 1],
               kdot_contact[i, 0], kdot_contact[i, 1], fz_qp[i, 0], fz_mj[i, 0], fz_qp[i, -1], fz_mj[i, -1]]
        jl = ",".join(names[j][:10] for j in np.flatnonzero(near[i]))
        tl = ",".join(names[j][:10] for j in np.flatnonzero(at[i]))
        print(" ".join(f"{x:7.1f}" if abs(x) >= 10 else f"{x:7.3f}" for x in row), jl or "-", tl or "-")


if __name__ == "__main__":
    main()
