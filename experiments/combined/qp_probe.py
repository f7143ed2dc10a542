"""Which task or bound of the whole-body QP keeps the asked k̇ from being planned?

Runs one standing trial, captures the QP of the tick nearest each ``--at`` time (cost rows
J, b, weights, regularization, equality, torque rows, box), re-solves it offline with
proxsuite (the as-run problem first: it must reproduce the controller's solution), then
with one piece changed at a time, and prints the planned k̇ and l̇ (A q̈ + Ȧ q̇, from the
equality rows: W_g + Q ρ) and each task group's weighted residual.

    PYTHONPATH=$PWD python experiments/combined/qp_probe.py \
        --set push.direction_deg=180 --set push.normalized_impulse=0.3688 --at 1.2 --at 1.5
"""

from __future__ import annotations

import argparse

import numpy as np
import proxsuite

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, load_scenario_mapping, simulate


def capture(trial, times):
    ctrl = trial.controller
    wbc = ctrl.wbc
    orig = wbc.solve
    shots: dict[float, dict] = {}
    clock = {"t": 0.0}
    step0 = ctrl.step

    def step(t_s, state):
        clock["t"] = t_s
        return step0(t_s, state)

    def solve(ldot, **kw):
        t = clock["t"]
        want = [x for x in times if abs(t - x) < 0.5 * wbc.dt and x not in shots]
        pre = (wbc.qdd_prev.copy(), wbc.rho_prev.copy()) if want else None
        sol = orig(ldot, **kw)
        if want:
            shots[want[0]] = dict(
                t=t, J=wbc.J.copy(), b=wbc.b.copy(), w=wbc.w.copy(), reg=wbc.reg.copy(),
                A=wbc.A_eq.copy(), beq=wbc.b_eq.copy(), lbox=wbc.l_box.copy(), ubox=wbc.u_box.copy(),
                C=None if not wbc.n_in else wbc.C_in.copy(), lc=None if not wbc.n_in else wbc.l_in.copy(),
                uc=None if not wbc.n_in else wbc.u_in.copy(), qdd_prev=pre[0], rho_prev=pre[1],
                x=np.concatenate([sol.qdd, sol.rho]), kdot_d=wbc.kdot_desired_nm.copy(), ldot_d=np.array(ldot))
        return sol

    ctrl.step = step
    wbc.solve = solve
    return shots


def solve_offline(wbc, s, w=None, lbox=None, ubox=None, torque_rows=True, jerk=True):
    nv, n = wbc.nv, wbc.n
    w = s["w"] if w is None else w
    J, b = s["J"], s["b"]
    Jw = J * w[:, None]
    reg = s["reg"] if jerk else np.r_[np.full(nv, wbc.p.qdd_weight), np.full(n - nv, wbc.p.rho_weight)]
    H = Jw.T @ J + np.diag(reg)
    g = -(Jw.T @ b)
    if jerk:
        g[:nv] -= wbc.jerk_w * s["qdd_prev"]
        g[nv:] -= wbc.rho_rate_w * s["rho_prev"]
    C, lc, uc = (s["C"], s["lc"], s["uc"]) if (torque_rows and s["C"] is not None) else (None, None, None)
    n_in = 0 if C is None else C.shape[0]
    qp = proxsuite.proxqp.dense.QP(n, 6, n_in, True)
    qp.settings.eps_abs = wbc.p.eps_abs
    qp.settings.eps_rel = 0.0
    qp.settings.max_iter = 2000
    qp.settings.verbose = False
    qp.init(H, g, s["A"], s["beq"], C, lc, uc, s["lbox"] if lbox is None else lbox,
            s["ubox"] if ubox is None else ubox)
    qp.solve()
    return qp.results.x.copy(), int(qp.results.info.status.value)


def report(wbc, s, x, label):
    nv = wbc.nv
    wrench = -s["A"][:, nv:] @ x[nv:]  # Q ρ = [f; Σ (p − c) × f] (A_eq = [A | −Q])
    ldot = wrench[:3].copy()
    ldot[2] -= wbc.mass * 9.81
    kdot = wrench[3:]
    r = s["J"] @ x - s["b"]
    wr = s["w"] * r**2
    groups = {"mom": wbc.r_mom, "pelvis": wbc.r_pel, "chest": wbc.r_chest, "feet": wbc.r_feet,
              "spine": wbc.r_spine, "posture": wbc.r_post}
    if wbc.r_ang is not None:
        groups["kdot"] = wbc.r_ang
    cost = " ".join(f"{k}={wr[v].sum():.3g}" for k, v in groups.items())
    print(f"  {label:<28} kdot=({kdot[0]:7.1f},{kdot[1]:7.1f},{kdot[2]:7.1f}) ldot_xy=({ldot[0]:7.1f},{ldot[1]:7.1f}) "
          f"ldot_z={ldot[2]:7.1f} | {cost}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="experiments/combined/scenarios/valkyrie_combined.yaml")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--at", action="append", type=float, default=[])
    ap.add_argument("--stop-joint", action="append", default=[],
                    help="variants: this joint's torque row freed on the side of the range stop it "
                         "rests on, with and without its q̈ locked on the stop")
    a = ap.parse_args()
    mapping = load_scenario_mapping(a.scenario, a.overrides)
    trial = assemble(parse_scenario(mapping, source=a.scenario))
    shots = capture(trial, a.at or [1.2])
    simulate(trial)
    wbc = trial.controller.wbc
    nv = wbc.nv
    names = ["base"] * 6 + list(trial.robot.joint_names)
    for _t, s in sorted(shots.items()):
        print(f"t = {s['t']:.3f} s: asked kdot_d = {s['kdot_d'][:2].round(1)}, ldot_d = {s['ldot_d'].round(1)}")
        report(wbc, s, s["x"], "as run (controller)")
        show = [trial.robot.joint_names.index(j) for j in a.stop_joint]
        if s["C"] is not None and show:
            cx = s["C"] @ s["x"]
            print("  as run: " + ", ".join(f"{trial.robot.joint_names[j]} qdd {s['x'][6 + j]:.1f} "
                                           f"Cx {cx[j]:.1f} in [{s['lc'][j]:.1f}, {s['uc'][j]:.1f}]" for j in show))
        x, st = solve_offline(wbc, s)
        report(wbc, s, x, f"offline (status {st})")
        qm = wbc.p.qdd_max - 1e-9
        jl = [names[k] for k in range(6, nv)
              if (s["lbox"][k] > -qm and abs(s["x"][k] - s["lbox"][k]) < 1e-3)
              or (s["ubox"][k] < qm and abs(s["x"][k] - s["ubox"][k]) < 1e-3)]
        print(f"  q̈ bounds active: {jl}")
        if s["C"] is not None:
            tau = s["C"] @ s["x"]
            act = [trial.robot.joint_names[j] for j in range(len(tau))
                   if min(tau[j] - s["lc"][j], s["uc"][j] - tau[j]) < 1e-3 * max(1.0, abs(s["uc"][j]))]
            print(f"  torque rows active: {act}")
        variants = []
        for grp, attr in (("pelvis", "r_pel"), ("chest", "r_chest"), ("spine", "r_spine"),
                          ("posture", "r_post"), ("feet", "r_feet"), ("mom", "r_mom")):
            w = s["w"].copy()
            w[getattr(wbc, attr)] *= 1e-3
            variants.append((f"{grp} weight x 1e-3", dict(w=w)))
        if wbc.r_ang is not None:
            w = s["w"].copy()
            w[wbc.r_ang] *= 100.0
            variants.append(("kdot weight x 100", dict(w=w)))
        for ax, name in ((slice(3, 6), "pelvis"), (slice(6, 9), "chest")):
            w = s["w"].copy()
            w[ax.start + 2] *= 1e-3  # the yaw row (world z) only
            variants.append((f"{name} yaw weight x 1e-3", dict(w=w)))
        w = s["w"].copy()
        w[3 + 2] *= 1e-3
        w[6 + 2] *= 1e-3
        variants.append(("pelvis+chest yaw x 1e-3", dict(w=w)))
        if wbc.r_ang is not None:
            for wz in (0.05, 0.5, 5.0):
                w = s["w"].copy()
                w[wbc.r_ang.start + 2] = wz
                sz = dict(s, b=s["b"].copy())
                sz["b"][wbc.r_ang.start + 2] = 0.0
                variants.append((f"kdot_z = 0, weight {wz}", dict(w=w, s=sz)))
        lb, ub = s["lbox"].copy(), s["ubox"].copy()
        lb[6:nv], ub[6:nv] = -wbc.p.qdd_max, wbc.p.qdd_max
        variants.append(("no joint-limit q̈ bounds", dict(lbox=lb, ubox=ub)))
        variants.append(("no torque rows", dict(torque_rows=False)))
        variants.append(("no jerk / rho-rate terms", dict(jerk=False)))
        for jn in a.stop_joint:
            j = trial.robot.joint_names.index(jn)
            if s["C"] is None:
                continue
            at_hi = s["ubox"][6 + j] < 1.0 and abs(s["ubox"][6 + j]) < abs(s["lbox"][6 + j])
            for lock in (False, True):
                sv = dict(s, lc=s["lc"].copy(), uc=s["uc"].copy())
                lb, ub = s["lbox"].copy(), s["ubox"].copy()
                if at_hi:  # on the upper stop: the stop pushes back (τ_stop ≤ 0)
                    sv["lc"][j] = -1e10
                    if lock:
                        lb[6 + j] = ub[6 + j]
                else:
                    sv["uc"][j] = 1e10
                    if lock:
                        ub[6 + j] = lb[6 + j]
                variants.append((f"{jn} stop side free{' +lock' if lock else ''}", dict(s=sv, lbox=lb, ubox=ub)))
        for label, kw in variants:
            x, st = solve_offline(wbc, kw.pop("s", s), **kw)
            report(wbc, s, x, f"{label} ({st})")


if __name__ == "__main__":
    main()
