"""Invariants of one trial of any standing controller, from its recorded signals.

Momentum achieved vs desired (linear l̇, angular k̇ where the controller asks for one), the
floating-base residual of M q̈ + h − Jᵀ f, friction cones (QP forces inside the pyramid,
ρ ≥ 0), torque clamping, joint limits, and the result's drift / slip / tilt.

    PYTHONPATH=$PWD python experiments/combined/invariants.py --set controller.type=combined \
        --set push.normalized_impulse=0.3 [--set push.direction_deg=90]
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
    a = ap.parse_args()
    mapping = load_scenario_mapping(a.scenario, a.overrides)
    trial = assemble(parse_scenario(mapping, source=a.scenario))
    run = simulate(trial)
    rec, res = run.recorder, run.result
    sig = rec.signal
    ld, la = sig("momentum/ldot_desired"), sig("momentum/ldot_achieved")
    kd, ka = sig("momentum/kdot_desired"), sig("momentum/kdot_achieved")
    out = {k: res[k] for k in ("recovered", "reason", "cause", "max_com_drift_m", "max_foot_slip_m",
                               "max_foot_rotation_deg", "tau_clamped_ticks", "max_base_residual",
                               "max_friction_ratio", "min_rho", "bang_up_s")}
    out["ldot_err_max_N"] = float(np.abs(la - ld).max())
    if kd is not None:
        on = sig("cmp/outside").astype(bool)
        out["cmp_outside_ticks"] = int(on.sum())
        if on.any():
            e = np.abs(ka[on, :2] - kd[on, :2])
            out["kdot_des_max_Nm"] = float(np.abs(kd[on, :2]).max())
            out["kdot_err_median_Nm"] = float(np.median(e))
            out["kdot_err_max_Nm"] = float(e.max())
            out["kdot_ratio_median"] = float(np.median(
                (ka[on, :2] * kd[on, :2]).sum(1) / np.maximum((kd[on, :2] ** 2).sum(1), 1e-9)))
    # where the CMP actually is (from the achieved momentum rate, r_cmp = c − z l̇_xy / f_z)
    # against the desired one, along the push direction, while the CMP is asked outside
    cmp_d = sig("cmp/desired")
    if cmp_d is not None and sig("cmp/outside").astype(bool).any():
        on = sig("cmp/outside").astype(bool)
        com = rec.trimmed("com")
        mass = trial.robot.total_mass_kg
        fz = la[:, 2] + mass * 9.81
        cmp_a = com[:, :2] - com[:, 2:3] * la[:, :2] / fz[:, None]
        th = np.radians(trial.scenario.push.direction_deg)
        u = np.array([np.cos(th), np.sin(th)])
        cop_m = rec.trimmed("cop_measured")
        ahead = (cmp_d[on] - sig("cop/desired")[on]) @ u
        out["cmp_desired_outside_median_mm"] = float(np.median(ahead) * 1e3)
        out["cmp_achieved_minus_cop_measured_median_mm"] = float(np.median((cmp_a[on] - cop_m[on]) @ u) * 1e3)
        out["cmp_achieved_minus_desired_median_mm"] = float(np.median((cmp_a[on] - cmp_d[on]) @ u) * 1e3)
    # joint-limit activity (within 0.5° of a position limit) and torque-limit activity
    model = trial.robot.pin_model
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    qj = rec.trimmed("qpos")[:, 7:]
    near = (qj < lo + np.radians(0.5)) | (qj > hi - np.radians(0.5))
    out["joint_limit_ticks"] = int(near.any(axis=1).sum())
    names = list(model.names)[2:]
    out["joints_at_limit"] = sorted({names[k] for k in np.nonzero(near.any(axis=0))[0]})
    td = sig("torque/desired")
    lim = np.asarray(trial.robot.torque_limit_nm)
    at = np.abs(td) >= 0.999 * lim
    out["torque_limit_ticks"] = int(at.any(axis=1).sum())
    out["joints_at_torque_limit"] = sorted({names[k] for k in np.nonzero(at.any(axis=0))[0]})
    f = sig("contact/qp_forces")  # (T, P, 3)
    mu = trial.robot.description.friction_mu
    fz = f[..., 2]
    ft = np.hypot(f[..., 0], f[..., 1])
    loaded = fz > 1.0
    out["qp_friction_ratio_max_loaded"] = float((ft[loaded] / fz[loaded]).max() / mu)
    q = rec.trimmed("q") if "q" in getattr(rec, "names", ()) else None
    if q is not None:
        out["q_shape"] = q.shape
    tc = sig("torque/clamped")
    out["clamped_max_joints"] = int(np.max(tc)) if tc is not None else None
    for k, v in out.items():
        print(f"{k}: {v}")


if __name__ == "__main__":
    main()
