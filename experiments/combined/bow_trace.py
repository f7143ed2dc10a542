"""The bow of a hip-strategy excursion against what the hips and the trunk joint can lift back.

Runs one standing trial and prints, every ``--every`` s: the relax levels, the height phase,
l̇_z asked / planned, the pelvis and chest world pitch, and for the trunk pitch joint and the
two hip pitch joints: angle, velocity, the QP's planned q̈ and its box bound (joint-limit
horizon), the inverse-dynamics torque the QP planned (``torque/desired``) against the
actuator limit, MuJoCo's range-stop torque on that joint (its joint-limit constraint rows
alone, from the physics step before the tick), and the gravitational moments that the actuators must lift:

* ``g_t2``: the static gravity torque at the trunk pitch joint (Pinocchio's generalized
  gravity of the subtree above it, N m; the sign of the joint's axis);
* ``Mg_hip``: the gravity moment of everything above the hips (pelvis, trunk, arms, head)
  about the hip pitch axis (world y at the hip joints' midpoint), (c_up − p_hip)_x · m_up g
  [N m], against the two hip pitch actuators' 2 τ_max.

All from the harness's MuJoCo state through a fresh Pinocchio data (not the controller's
bookkeeping); the QP quantities are the controller's own.

    PYTHONPATH=$PWD python experiments/combined/bow_trace.py --set robot=talos \
        --set controller.type=combined --set push.normalized_impulse=0.44375
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
from trace_common import assemble_trial, pitch_deg, trace_parser  # next to this script

from vhip_wbc.trial import simulate


def main() -> None:
    ap = trace_parser(__doc__)
    ap.add_argument("--trunk", default="torso_2_joint")
    ap.add_argument("--hips", default="leg_left_3_joint,leg_right_3_joint")
    ap.add_argument("--legs", default="leg_left_1_joint,leg_right_1_joint", help="each leg's root joint")
    a = ap.parse_args()
    trial = assemble_trial(a.scenario, a.overrides)
    ctrl, robot, sim = trial.controller, trial.robot, trial.sim
    model = robot.pin_model
    pdata = model.createData()
    names = list(robot.joint_names)
    jt = names.index(a.trunk)
    jh = [names.index(j) for j in a.hips.split(",")]
    sel = [jt, *jh]
    pin_j = {n: model.getJointId(n) for n in [a.trunk, *a.hips.split(","), *a.legs.split(",")]}
    mjm = sim.model
    jid = [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_JOINT, names[k]) for k in sel]
    dof = [int(mjm.jnt_dofadr[j]) for j in jid]
    pel = mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_BODY, robot.description.pelvis_body)
    chest = mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_BODY, robot.description.chest_body)
    tau_max = np.asarray(robot.torque_limit_nm, float)
    rows: list[tuple] = []
    step0 = ctrl.step
    nxt = {"t": a.t0}

    def step(t_s, state):
        out = step0(t_s, state)
        if a.t0 <= t_s <= a.t1 and t_s >= nxt["t"] - 1e-9:
            nxt["t"] += a.every
            q, v = state.q, state.v
            sol, wbc = ctrl.solution, ctrl.wbc
            pin.centerOfMass(model, pdata, q, True)
            g = pin.computeGeneralizedGravity(model, pdata, q)
            m_tot, c_tot = pdata.mass[0], pdata.com[0]
            legs = [pin_j[n] for n in a.legs.split(",")]
            m_up = m_tot - sum(pdata.mass[j] for j in legs)
            c_up = (m_tot * c_tot - sum(pdata.mass[j] * pdata.com[j] for j in legs)) / m_up
            pin.forwardKinematics(model, pdata, q)
            hips = [pin_j[n] for n in a.hips.split(",")]
            p_hip = np.mean([pdata.oMi[j].translation for j in hips], axis=0)
            mg_hip = (c_up - p_hip)[0] * m_up * 9.81
            s = out.signals
            lvl = s["relax/level"]
            d = sim.data
            stop = np.zeros(len(sel))  # range-stop torque: MuJoCo's joint-limit constraint rows alone
            for r in range(d.nefc):
                if d.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT and d.efc_id[r] in jid:
                    i = jid.index(d.efc_id[r])
                    stop[i] += d.efc_force[r] * np.ravel(d.efc_J)[r * mjm.nv + dof[i]]
            rows.append((t_s, int(s["cmp/outside"]), lvl[0], lvl[1], int(s["height/phase"]),
                         s["momentum/ldot_desired"][2], s["momentum/ldot_achieved"][2],
                         pitch_deg(d.xmat[pel]), pitch_deg(d.xmat[chest]), g[6 + jt], mg_hip,
                         [(np.degrees(q[7 + k]), v[6 + k], sol.qdd[6 + k], wbc.l_box[6 + k], wbc.u_box[6 + k],
                           sol.tau_desired_nm[k], tau_max[k], stop[i]) for i, k in enumerate(sel)]))
        return out

    ctrl.step = step
    run = simulate(trial)
    res = run.result
    print(f"recovered {res['recovered']}, reason {res['reason']}, cause {res['cause']}; events {res['events']}")
    print(f"m_up = upper body above the hips; hips: {a.hips} (2 x {tau_max[jh[0]]:.0f} N m), "
          f"trunk: {a.trunk} ({tau_max[jt]:.0f} N m)")
    head = (f"{'t':>6} out lvl_tr lvl_pel ph {'lz_ask':>7} {'lz_pl':>7} {'pel':>6} {'chest':>6} "
            f"{'g_t2':>6} {'Mg_hip':>7} | per joint: q(deg) qd qdd_plan [lo,hi] tau_plan/limit stop_tau")
    print(head)
    for r in rows:
        js = "  ".join(f"{q:6.1f} {qd:5.2f} {qdd:6.1f} [{lo:6.1f},{hi:6.1f}] {tau:6.1f}/{lim:.0f} {fc:6.1f}"
                       for q, qd, qdd, lo, hi, tau, lim, fc in r[11])
        print(f"{r[0]:6.3f} {r[1]:3d} {r[2]:6.3f} {r[3]:7.3f} {r[4]:2d} {r[5]:7.1f} {r[6]:7.1f} {r[7]:6.1f} "
              f"{r[8]:6.1f} {r[9]:6.1f} {r[10]:7.1f} | {js}")


if __name__ == "__main__":
    main()
