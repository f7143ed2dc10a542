"""Nominal standing postures of the URDF robots (talos, g1): CoM height vs knee bend.

For a knee angle θ the hip pitch is solved (Newton) so that the CoM lies over the
midpoint of the two sole centres, with the ankle pitch = −(hip pitch + θ) so that the
feet stay parallel to the pelvis (pelvis and feet level, legs in the sagittal plane);
arms and spine stay at the description's nominal angles. Prints the CoM height above the
soles against θ, and the posture at a chosen knee angle as YAML lines for the
description's ``nominal_posture_rad``.

    python experiments/real_robots/nominal_posture.py talos [--height 0.86]

The heights in robots/<robot>/<robot>.yaml were chosen from this table (see the robot
READMEs): z0 at the nominal bend, z_max at a knee bend ≥ 15° (a raise the legs can
reach without straightening), z_min at a deep bend.
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from vhip_wbc.robot import load_robot

# (hip pitch, knee, ankle pitch) joint names per side; knee flexion positive
LEGS = {
    "talos": {s: (f"leg_{s}_3_joint", f"leg_{s}_4_joint", f"leg_{s}_5_joint")
              for s in ("left", "right")},
    "g1": {s: (f"{s}_hip_pitch_joint", f"{s}_knee_joint", f"{s}_ankle_pitch_joint")
           for s in ("left", "right")},
}


def com_above_soles(robot, q: np.ndarray) -> np.ndarray:
    """CoM minus the midpoint of the two sole sites (m), Pinocchio."""
    pm = robot.pin_model
    pd = pm.createData()
    com = pin.centerOfMass(pm, pd, q)
    pin.framesForwardKinematics(pm, pd, q)
    desc = robot.description
    soles = [pd.oMf[pm.getFrameId(f.sole_site)].translation
             for f in (desc.left_foot, desc.right_foot)]
    return com - np.mean(soles, axis=0)


def posture_for_knee(robot, legs: dict, knee_rad: float) -> tuple[np.ndarray, float]:
    """(q, hip pitch) with the given knee bend and the CoM over the sole midpoint."""
    q = robot.q_pin(robot.standing_state()[0])
    index = {n: 7 + k for k, n in enumerate(robot.joint_names)}

    def with_hip(h: float) -> np.ndarray:
        qx = q.copy()
        for hip, knee, ankle in legs.values():
            qx[index[hip]], qx[index[knee]], qx[index[ankle]] = h, knee_rad, -(h + knee_rad)
        return qx

    h = -0.5 * knee_rad
    for _ in range(50):
        r = com_above_soles(robot, with_hip(h))[0]
        if abs(r) < 1e-12:
            break
        dr = (com_above_soles(robot, with_hip(h + 1e-7))[0] - r) / 1e-7
        h -= r / dr
    return with_hip(h), h


def knee_for_height(robot, legs: dict, height_m: float) -> float:
    """The knee bend (rad, in (5°, 120°)) whose CoM-over-soles posture is ``height_m`` high."""
    lo, hi = np.radians(5.0), np.radians(120.0)
    for _ in range(60):  # the CoM height falls monotonically with the bend
        mid = 0.5 * (lo + hi)
        if com_above_soles(robot, posture_for_knee(robot, legs, mid)[0])[2] > height_m:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("robot", choices=sorted(LEGS))
    parser.add_argument("--height", type=float, nargs="*", default=[],
                        help="CoM heights above the soles (m) to solve the posture for")
    args = parser.parse_args()
    robot = load_robot(args.robot)
    legs = LEGS[args.robot]
    print("knee (deg)  hip pitch (rad)  CoM above soles (m)")
    for deg in range(10, 95, 5):
        q, h = posture_for_knee(robot, legs, np.radians(deg))
        print(f"{deg:10d}  {h:15.4f}  {com_above_soles(robot, q)[2]:.4f}")
    for height in args.height:
        knee = knee_for_height(robot, legs, height)
        q, h = posture_for_knee(robot, legs, knee)
        off = com_above_soles(robot, q)
        print(f"# CoM {off[2]:.9f} m above the soles (Δx {off[0]:.1e} m): knee "
              f"{np.degrees(knee):.2f}°")
        for hip, kn, ankle in legs.values():
            for name, angle in ((hip, h), (kn, knee), (ankle, -(h + knee))):
                print(f"  {name}: {angle:.9f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
