"""Time series of one standing trial, every 50 ms: CoM, ICP, desired CoP, ICP margin, CMP
flag, height phase, asked vs planned momentum rates, centroidal angular momentum, pelvis
pitch, spine / hip / shoulder pitch, foot slip, measured CoP and normal force.

    python experiments/combined/series.py --direction 0 --impulse 0.3891 [--controller combined]
        [--set controller.KEY=V ...]

k is recomputed with Pinocchio from the recorded MuJoCo state (not the controller's own
estimate); everything else is a recorded channel. Joint names are valkyrie_scale's or
Talos's (the first that exists).
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, load_scenario_mapping, simulate

JOINTS = {"spine": ("spine_pitch", "torso_2_joint"), "hip": ("left_hip_pitch", "leg_left_3_joint"),
          "shoulder": ("left_shoulder_pitch", "arm_left_1_joint")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/valkyrie_rear_default.yaml")
    ap.add_argument("--controller", default="combined")
    ap.add_argument("--direction", type=float, default=0.0)
    ap.add_argument("--impulse", type=float, required=True)
    ap.add_argument("--every-s", type=float, default=0.05)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=V")
    args = ap.parse_args()
    over = [f"controller.type={args.controller}", f"push.direction_deg={args.direction}",
            f"push.normalized_impulse={args.impulse}", *args.set]
    trial = assemble(parse_scenario(load_scenario_mapping(args.scenario, over), source=args.scenario))
    run = simulate(trial)
    rec, robot = run.recorder, trial.robot
    res = run.result
    print(f"{res['reason']} (cause {res.get('cause')}), {res['sim_s']:.2f} s simulated")
    names = robot.joint_names
    idx = {k: next((names.index(n) for n in cand if n in names), None) for k, cand in JOINTS.items()}
    model, data = robot.pin_model, robot.pin_model.createData()

    def sig(name: str, width: int) -> np.ndarray:
        s = rec.signal(name)
        return np.zeros((rec.n, width)) if s is None else np.asarray(s, float).reshape(rec.n, -1)

    out, phase = sig("cmp/outside", 1), sig("height/phase", 1)
    cop_d, kd_d = sig("cop/desired", 2), sig("momentum/kdot_desired", 3)
    ld_d, ld_a = sig("momentum/ldot_desired", 3), sig("momentum/ldot_achieved", 3)
    kd_a = sig("momentum/kdot_achieved", 3)
    step = max(1, int(round(args.every_s / trial.scenario.control_dt_s)))
    print("   t     c_x    c_z   xi_x  cop_d  marg_mm out ph  ldx d/a        kdy d/a       k_y  pelvis"
          "  spine    hip  shoulder slip_mm cop_meas  fz_N")
    for i in range(0, rec.n, step):
        q = robot.q_pin(rec.qpos[i])
        v = robot.v_pin(rec.qpos[i], rec.qvel[i])
        pin.computeCentroidalMomentum(model, data, q, v)
        rot = pin.Quaternion(q[3:7]).toRotationMatrix()
        pitch = np.degrees(np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0])))
        joint = {k: (np.degrees(q[7 + j]) if j is not None else np.nan) for k, j in idx.items()}
        print(f"{rec.t[i]:5.2f} {rec.com[i, 0]:+.3f} {rec.com[i, 2]:.3f} {rec.icp[i, 0]:+.3f} {cop_d[i, 0]:+.3f}"
              f" {rec.polygon_margin[i] * 1e3:+7.1f} {int(out[i, 0]):3d} {int(phase[i, 0]):2d}"
              f" {ld_d[i, 0]:+6.1f}/{ld_a[i, 0]:+6.1f} {kd_d[i, 1]:+6.1f}/{kd_a[i, 1]:+6.1f} {data.hg.angular[1]:+6.1f}"
              f" {pitch:+6.1f} {joint['spine']:+6.1f} {joint['hip']:+6.1f} {joint['shoulder']:+8.1f}"
              f" {rec.foot_slip[i] * 1e3:7.1f} {rec.cop_measured[i, 0]:+.3f} {rec.mj_forces[i, :, 2].sum():6.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
