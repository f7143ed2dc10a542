"""The rise of predictive ``vertical_motion`` from behind, tick by tick: what decides the boundary.

Columns (every ``--every`` s in the window; world x is the push's direction for a rear push):

* ``xi``/``edge``/``marg``: the ICP (Eq. 2-9, the harness's, ω at the current height), the
  polygon's front edge (max x of the loaded feet's contact points) and the ICP's signed
  distance to the polygon [mm];
* ``copd``/``cop``: the desired CoP (Eq. 2-12, clamped) and MuJoCo's measured CoP [mm];
  ``cmp``: MuJoCo's CMP c_x − c_z F_x / F_z from the floor's contact forces [mm] (its offset
  from the CoP is the whole-body angular momentum's effect, k̇_y = (cmp − cop)·F_z);
* ``z``, ``zd``, ``zdd``: CoM height [m], vertical velocity [m/s] and acceleration (finite
  difference) [m/s²] against ``zddd`` the law's z̈_d and ``ph`` its phase;
* ``Fz``: MuJoCo's total normal force [N]; ``lz d/p``: l̇_z desired / planned by the QP [N];
* ``fr``: MuJoCo's worst friction ratio |f_t|/(μ f_n) over the contacts (μ = 1.0, MuJoCo's);
  ``frq``: the QP's worst per-point ratio |f_t|/f_n against the QP's μ (0.8; the pyramid
  inscribed in the cone allows μ/√2 along a diagonal);
* ``k_y``: centroidal angular momentum about world y, Pinocchio on the recorded MuJoCo state
  [N m s]; ``kdy p/m``: k̇_y planned by the QP (A q̈ + Ȧq̇) / delivered (finite difference);
* ``res``: the QP's floating-base residual; ``tilt``/``slip``: the worst foot's [deg]/[mm].

Summary: the VHIP capture test on the measured state at the first bang (vhip_wbc.pendulum:
x_cp of the LIP, the force-constrained bang-bang and the height bound Eq. 3-17 against the
CoM's distance behind the polygon's front edge), the ICP-weighted CMP−CoP offset (as in
capture_trace.py: ∫ ω e^{−ω(t − t0)} (cmp_x − cop_x) dt over the window, the constant offset
with the same effect on ξ), the same weighting of the measured CoP's distance behind the
front edge (``cop_deficit``), and the peaks.

    PYTHONPATH=$PWD python experiments/combined/vm_rise_trace.py --set push.normalized_impulse=0.365625
"""

from __future__ import annotations

import json

import numpy as np
from trace_common import centroidal_angular_momentum, simulate_trial, trace_parser  # next to this script

from vhip_wbc.constants import GRAVITY_MPS2
from vhip_wbc.pendulum.bangbang import capture_gain


def zmax_gain(z0: float, z_max: float, g: float = GRAVITY_MPS2) -> float:
    """x_cp,zmax / ẋ0, Eq. (3-17)."""
    dz = z_max - z0
    return z0 * (np.sqrt(2 * dz) + np.sqrt(z_max)) / (np.sqrt(g) * (z0 + 2 * dz + np.sqrt(2 * z_max * dz)))


def main() -> None:
    ap = trace_parser(__doc__, t0=1.0, t1=2.0, every=0.02)
    ap.add_argument("--controller", default="vertical_motion")
    ap.add_argument("--trigger", default="predictive")
    ap.add_argument("--json", action="store_true", help="the summary only")
    a = ap.parse_args()
    overrides = [f"controller.type={a.controller}"]
    if a.controller != "default":
        overrides.append(f"controller.trigger={a.trigger}")
    trial, run = simulate_trial(a.scenario, overrides + a.overrides)
    rec, res = run.recorder, run.result
    t = rec.trimmed("t")
    n = len(t)
    dt = float(t[1] - t[0])
    k, kd_mj = centroidal_angular_momentum(trial, run)
    s = rec.signal
    com, cv = rec.trimmed("com"), rec.trimmed("com_vel")
    zdd = np.full(n, np.nan)
    zdd[1:] = (cv[1:, 2] - cv[:-1, 2]) / dt
    icp, marg = rec.trimmed("icp"), rec.trimmed("polygon_margin")
    poly, pc = rec.trimmed("polygon"), rec.trimmed("polygon_count")
    fpts = rec.trimmed("mj_forces")
    f = fpts.sum(axis=1)
    cop = rec.trimmed("cop_measured")
    with np.errstate(divide="ignore", invalid="ignore"):
        cmp_x = com[:, 0] - com[:, 2] * f[:, 0] / f[:, 2]
        fq = s("contact/qp_forces")
        frq = np.nanmax(np.where(fq[..., 2] > 1.0, np.hypot(fq[..., 0], fq[..., 1]) / fq[..., 2], 0.0), axis=1)
    fr = rec.trimmed("friction_ratio")
    copd, ph, zddd = s("cop/desired"), s("height/phase"), s("height/zdd_desired")
    ld_d, ld_p = s("momentum/ldot_desired"), s("momentum/ldot_achieved")
    kd_p = s("momentum/kdot_achieved")
    res_b = s("qp/base_residual")
    tilt, slip = rec.trimmed("foot_tilt"), rec.trimmed("foot_slip")
    edge = np.array([poly[i, :pc[i], 0].max() if pc[i] else np.nan for i in range(n)])
    win = (t >= a.t0) & (t <= a.t1)
    out = {k_: res.get(k_) for k_ in ("recovered", "reason", "cause", "end_s", "bang_up_s", "bang_down_s",
                                       "max_com_height_m")}
    out["events"] = res.get("events")
    law = getattr(trial.controller, "height_law", None)
    vm = getattr(law, "params", None)
    omega0 = np.sqrt(GRAVITY_MPS2 / float(com[0, 2]))
    if res.get("bang_up_s") is not None and vm is not None:
        i0 = int(np.searchsorted(t, res["bang_up_s"]))
        d = float(edge[i0] - com[i0, 0])
        xd = float(cv[i0, 0])
        z0 = float(com[i0, 2])
        out["at_bang"] = {
            "t_s": float(t[i0]), "com_behind_edge_m": round(d, 4), "com_vel_mps": round(xd, 4),
            "z_m": round(z0, 4), "icp_margin_mm": round(float(marg[i0] * 1e3), 1),
            "xcp_lip_m": round(xd / omega0, 4),
            "xcp_bang_m": round(capture_gain(z0, vm.z_max_m, vm.zdd_c) * xd, 4),
            "xcp_zmax_m": round(zmax_gain(z0, vm.z_max_m) * xd, 4),
        }
    out["z_max_reached_m"] = round(float(com[win, 2].max()), 4)
    out["icp_margin_min_mm"] = round(float(marg[win].min() * 1e3), 1)
    out["t_icp_margin_min_s"] = round(float(t[win][np.argmin(marg[win])]), 3)
    delta = np.nan_to_num(cmp_x - cop[:, 0])
    w = omega0 * np.exp(-omega0 * (t - a.t0)) * win
    out["icp_weighted_cmp_offset_mm"] = round(float((w * delta).sum() * dt * 1e3), 1)
    out["icp_weighted_cop_deficit_mm"] = round(float((w * np.nan_to_num(cop[:, 0] - edge)).sum() * dt * 1e3), 1)
    out["k_y_range_nms"] = [round(float(k[win, 1].min()), 1), round(float(k[win, 1].max()), 1)]
    out["fr_max"] = round(float(fr[win].max()), 3)
    out["frq_max"] = round(float(np.nanmax(frq[win])), 3)
    out["base_residual_max"] = float(np.nanmax(res_b[win]))
    if a.json:
        print(json.dumps(out, indent=1, default=float))
        return
    for key, val in out.items():
        print(f"{key}: {val}")
    print(f"{'t':>6} {'xi':>5} {'edge':>5} {'marg':>6} {'copd':>5} {'cop':>5} {'cmp':>5} {'z':>6} {'zd':>6} "
          f"{'zdd':>6} {'zddd':>6} ph {'Fz':>6} {'lz d/p':>11} {'fr':>5} {'frq':>5} {'k_y':>6} {'kdy p/m':>11} "
          f"{'res':>7} tilt slip")
    step = max(1, round(a.every / dt))
    for i in range(0, n, step):
        if not win[i]:
            continue
        print(f"{t[i]:6.3f} {icp[i, 0] * 1e3:5.0f} {edge[i] * 1e3:5.0f} {marg[i] * 1e3:6.1f} {copd[i, 0] * 1e3:5.0f} "
              f"{cop[i, 0] * 1e3:5.0f} {cmp_x[i] * 1e3:5.0f} {com[i, 2]:6.3f} {cv[i, 2]:6.3f} {zdd[i]:6.2f} "
              f"{zddd[i]:6.2f} {int(ph[i]):2d} {f[i, 2]:6.0f} {ld_d[i, 2]:5.0f}/{ld_p[i, 2]:5.0f} {fr[i]:5.2f} "
              f"{frq[i]:5.2f} {k[i, 1]:6.1f} {kd_p[i, 1]:5.0f}/{kd_mj[i, 1]:5.0f} {res_b[i]:7.1e} "
              f"{np.degrees(tilt[i]):4.1f} {slip[i] * 1e3:4.1f}")


if __name__ == "__main__":
    main()
