"""Tables and figures of experiments/model_gap from its runs/ (see README.md).

    python experiments/model_gap/make_figures.py
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).parent
RUNS = HERE / "runs"
MASS = {"valkyrie": 127.3, "atlas": 155.9}


def plain(name: str) -> dict[str, float] | None:
    """Max recoverable normalized impulse per controller of an ordinary search."""
    p = RUNS / name / "results.json"
    if not p.exists():
        return None
    doc = json.loads(p.read_text())
    return {r["controller"]: r["max_normalized_impulse"] for r in doc["results"]}


def gain(row: dict[str, float] | None) -> float | None:
    if not row or row.get("default") in (None, 0) or row.get("vertical_motion") is None:
        return None
    return 100.0 * (row["vertical_motion"] - row["default"]) / row["default"]


def profiles(summary: dict) -> None:
    from vhip_wbc.scenario import parse_scenario
    from vhip_wbc.sim.perturbations import profile_scales

    names = ["constant", "half_sine", "triangle", "samples"]
    rows = {n: plain(f"profile_{n}") for n in names}
    summary["profiles"] = {n: {**(r or {}), "gain_pct": gain(r)} for n, r in rows.items()}
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.2))
    for n in names:
        push = {"direction_deg": 0, "normalized_impulse": 0.3, "start_s": 0.0, "profile": n}
        if n == "samples":
            push["profile_csv"] = str(HERE / "push_hand_like.csv")
        else:
            push["duration_s"] = 0.15
        spec = parse_scenario({"robot": "valkyrie_scale", "push": push}).push
        steps = round(spec.duration_s / 0.001)
        f = profile_scales(spec, steps, 0.001) * 0.3 * MASS["valkyrie"] / spec.duration_s
        a.plot(np.arange(steps) * 0.001, f, label=n)
    a.set_xlabel("t from push start (s)")
    a.set_ylabel("force (N) at i = 0.3 m/s")
    a.legend(fontsize=7)
    a.set_title("equal-impulse profiles", fontsize=9)
    x = np.arange(len(names))
    for k, c in enumerate(("default", "vertical_motion")):
        vals = [(rows[n] or {}).get(c) or 0.0 for n in names]
        b.bar(x + (k - 0.5) * 0.38, vals, 0.38, label=c)
    b.set_xticks(x, names, fontsize=8)
    b.set_ylim(0.25, None)
    b.set_ylabel("max recoverable i (m/s)")
    b.set_title("Valkyrie, rear push, perfect robot", fontsize=9)
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "profiles.png", dpi=120)
    plt.close(fig)


def atlas(summary: dict) -> None:
    names = ["perfect", "preset", "latency", "velocity_noise", "stiction", "torque_tracking", "model_error"]
    out = {}
    for n in names:
        r = plain(f"atlas_{n}")
        out[n] = {**(r or {}), "gain_pct": gain(r)}
    summary["atlas_factors"] = out
    have = [n for n in names if out[n].get("gain_pct") is not None]
    if not have:
        return
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.bar(have, [out[n]["gain_pct"] for n in have], color="tab:blue")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel("rear gain vertical motion vs default (%)")
    ax.set_title("Atlas-like, rear force push: one factor at a time (seed 0)", fontsize=9)
    plt.setp(ax.get_xticklabels(), rotation=25, fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "atlas_factors.png", dpi=120)
    plt.close(fig)


def valkyrie_mc(summary: dict) -> None:
    for p in sorted(RUNS.glob("valkyrie_sea*_mc*/results.json")):
        doc = json.loads(p.read_text())
        summary[p.parent.name] = {
            "samples": doc["samples"], "seed": doc["seed"],
            "results": [{k: r[k] for k in ("controller", "median_normalized_impulse", "p10_normalized_impulse",
                                            "p90_normalized_impulse", "samples_normalized_impulse", "trials")}
                        for r in doc["results"]],
            "gains": doc["gains"], "wall_s": doc["stats"]["wall_s"], "trials_run": doc["stats"]["trials_run"]}


#: single-factor points of run_atlas_sensitivity.sh: factor -> [(run, magnitude as a multiple
#: of the atlas_hydraulic preset's value, label of the magnitude)]; 0 = the perfect robot
SENS_FACTORS: dict[str, list[tuple[str, float, str]]] = {
    "latency": [("latency_1", 1 / 3, "1 tick"), ("latency_3", 1.0, "3 ticks"), ("latency_6", 2.0, "6 ticks")],
    "velocity noise": [("velocity_noise_x0.5", 0.5, "x0.5"), ("velocity_noise_x1", 1.0, "x1"),
                       ("velocity_noise_x1.5", 1.5, "x1.5"), ("velocity_noise_x2", 2.0, "x2")],
    "velocity noise, base only": [("velocity_noise_base_x1", 1.0, "x1")],
    "velocity noise, joints only": [("velocity_noise_joint_x1", 1.0, "x1")],
    "position noise": [("position_noise_x1", 1.0, "x1"), ("position_noise_x2", 2.0, "x2")],
    "joint friction (Coulomb, stiction, viscous)": [("friction_x1", 1.0, "x1"), ("friction_x2", 2.0, "x2"),
                                                    ("friction_x4", 4.0, "x4")],
    "torque bandwidth (CoP tracking)": [("bandwidth_30hz", 0.5, "30 Hz"), ("bandwidth_15hz", 1.0, "15 Hz"),
                                        ("bandwidth_7.5hz", 2.0, "7.5 Hz")],
    "torque delay": [("torque_delay_2", 1.0, "2 ticks"), ("torque_delay_4", 2.0, "4 ticks")],
    "torque noise": [("torque_noise_3", 1.0, "3 N m"), ("torque_noise_6", 2.0, "6 N m")],
    "model error (mass, CoM estimate)": [("model_error_x0.5", 0.5, "x0.5"), ("model_error_x1", 1.0, "x1"),
                                         ("model_error_x2", 2.0, "x2")],
}
LEAVE_ONE_OUT = ["preset", "preset_no_latency", "preset_no_velocity_noise", "preset_no_position_noise",
                 "preset_no_friction", "preset_no_torque_tracking", "preset_no_model_error"]


def atlas_sensitivity(summary: dict) -> None:
    """Gain vs each factor's magnitude, and the preset with one factor left out."""
    base = plain("atlas_sens/perfect")
    if base is None:
        return
    out: dict = {"perfect": {**base, "gain_pct": gain(base)}, "factors": {}, "leave_one_out": {}}
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1.4, 1]})
    for name, points in SENS_FACTORS.items():
        xs, gs, rows = [0.0], [gain(base)], []
        for run, x, label in points:
            r = plain(f"atlas_sens/{run}")
            if r is None:
                continue
            rows.append({"run": run, "magnitude": label, "multiple": x, **r, "gain_pct": gain(r)})
            xs.append(x)
            gs.append(gain(r))
        out["factors"][name] = rows
        if len(xs) > 2:
            a.plot(xs, gs, "o-", label=name)
        elif len(xs) == 2:
            a.plot(xs[1:], gs[1:], "s", label=name)
    pre = plain("atlas_sens/preset")
    if pre is not None:
        a.axhline(gain(pre), color="k", ls="--", lw=0.8, label="whole preset")
    a.axhline(0, color="k", lw=0.5)
    a.set_xlabel("magnitude (multiple of the atlas_hydraulic value; 0 = perfect)")
    a.set_ylabel("gain vertical motion vs default (%)")
    a.set_title("Atlas-like, rear force push, one factor at a time (seed 0, res 0.005 m/s)", fontsize=8)
    a.legend(fontsize=6)
    names, vals = [], []
    for run in LEAVE_ONE_OUT:
        r = plain(f"atlas_sens/{run}")
        if r is None:
            continue
        out["leave_one_out"][run] = {**r, "gain_pct": gain(r)}
        names.append(run.replace("preset_no_", "without "))
        vals.append(gain(r))
    b.barh(names, vals, color=["k"] + ["tab:blue"] * (len(vals) - 1))
    b.axvline(0, color="k", lw=0.5)
    b.axvline(gain(base), color="tab:green", ls="--", lw=0.8, label="perfect")
    b.set_xlabel("gain (%)")
    b.set_title("the preset with one factor removed", fontsize=8)
    b.legend(fontsize=6)
    plt.setp(b.get_yticklabels(), fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "atlas_sensitivity.png", dpi=120)
    plt.close(fig)
    summary["atlas_sensitivity"] = out


def ball_row(name: str) -> dict | None:
    """Max release offset and the boundary's measured impulse per controller (ball search)."""
    p = RUNS / name / "results.json"
    if not p.exists():
        return None
    doc = json.loads(p.read_text())
    return {r["controller"]: {"release_offset_m": r["max_normalized_impulse"], "impulse_ns": r["max_impulse_ns"],
                              "min_failed_release_offset_m": r["min_failed_normalized_impulse"]}
            for r in doc["results"]}


def atlas_ball(summary: dict) -> None:
    out = {}
    for p in sorted((RUNS / "atlas_ball").glob("*/results.json")):
        if "_mc" in p.parent.name:  # Monte Carlo folders: atlas_preset_mc()
            continue
        row = ball_row(f"atlas_ball/{p.parent.name}")
        if not row or "default" not in row or "vertical_motion" not in row:
            continue
        d, v = row["default"], row["vertical_motion"]
        row["gain_impulse_pct"] = 100.0 * (v["impulse_ns"] - d["impulse_ns"]) / d["impulse_ns"]
        row["gain_offset_pct"] = 100.0 * (v["release_offset_m"] - d["release_offset_m"]) / d["release_offset_m"]
        out[p.parent.name] = row
    if not out:
        return
    summary["atlas_ball"] = out
    mc = atlas_preset_mc(summary)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.4))
    names = list(out)
    y = np.arange(len(names))
    a.barh(y - 0.2, [out[n]["gain_offset_pct"] for n in names], 0.4, label="by release offset")
    a.barh(y + 0.2, [out[n]["gain_impulse_pct"] for n in names], 0.4, label="by measured impulse")
    a.set_yticks(y, names, fontsize=7)
    a.axvline(0, color="k", lw=0.5)
    a.set_xlabel("gain vertical motion vs default (%)")
    a.set_title("Atlas-like, ball push, seed 0 (res 0.05 m of offset)", fontsize=8)
    a.legend(fontsize=6)
    for k, gains in enumerate(mc.values()):
        b.plot(gains, [k] * len(gains), "o", alpha=0.6)
        b.plot([np.median(gains)], [k], "k|", ms=16)
    b.set_yticks(range(len(mc)), list(mc), fontsize=7)
    b.axvline(0, color="k", lw=0.5)
    b.set_xlabel("paired gain per draw (%)  (bar: median)")
    b.set_title("4 draws (--samples 4 --seed 0)", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "atlas_ball.png", dpi=120)
    plt.close(fig)


def atlas_preset_mc(summary: dict) -> dict[str, list[float]]:
    """Per-draw paired gains of the 4-draw runs of run_atlas_preset_mc.sh."""
    out: dict[str, list[float]] = {}
    rows: dict = {}
    for label, run in (("force, preset", "atlas_sens/preset_mc4"), ("force, velocity noise x1",
                       "atlas_sens/velocity_noise_x1_mc4"), ("ball, preset (offset)", "atlas_ball/preset_mc4")):
        draws = sorted((RUNS / run / "samples").glob("s*/results.json"))
        per = []
        for p in draws:
            r = {x["controller"]: x for x in json.loads(p.read_text())["results"]}
            d, v = r["default"], r["vertical_motion"]
            per.append({"draw": p.parent.name, "default": d["max_normalized_impulse"],
                        "vertical_motion": v["max_normalized_impulse"], "default_impulse_ns": d["max_impulse_ns"],
                        "vertical_motion_impulse_ns": v["max_impulse_ns"],
                        "gain_pct": 100.0 * (v["max_normalized_impulse"] / d["max_normalized_impulse"] - 1.0),
                        "gain_impulse_pct": 100.0 * (v["max_impulse_ns"] / d["max_impulse_ns"] - 1.0)})
        if per:
            out[label] = [x["gain_pct"] for x in per]
            rows[run] = per
            if label.startswith("ball"):
                out["ball, preset (impulse)"] = [x["gain_impulse_pct"] for x in per]
    summary["atlas_preset_mc"] = rows
    return out


def side_loss(summary: dict) -> None:
    p = HERE / "side_loss.json"
    if not p.exists():
        return
    rows = json.loads(p.read_text())
    summary["side_loss"] = [{k: r[k] for k in ("variant", "controller", "recovered", "reason", "cause", "fire_s",
                                                "fire_icp_error_measured_m", "fire_icp_error_true_m",
                                                "max_com_height_m")} | {"right_foot": r["feet"]["right"]}
                            for r in rows]
    vm = [r for r in rows if r["controller"] == "vertical_motion"]
    fig, ax = plt.subplots(figsize=(7, 3.6))
    y = np.arange(len(vm))
    ax.barh(y - 0.2, [100 * r["feet"]["right"]["max_slip_m"] for r in vm], 0.4, label="displacement (cm)",
            color=["tab:red" if not r["recovered"] else "tab:blue" for r in vm])
    ax.barh(y + 0.2, [100 * r["feet"]["right"]["max_lift_m"] for r in vm], 0.4, label="lift (cm)", color="0.6")
    ax.axvline(5.0, color="k", ls="--", lw=0.8, label="foot_slipped criterion 5 cm")
    ax.set_yticks(y, [r["variant"] for r in vm], fontsize=7)
    ax.set_xlabel("right (push-side) foot: max horizontal displacement / lift (cm)")
    ax.set_title("Valkyrie, 90° push i = 0.45 m/s, vertical motion (red: fell)", fontsize=8)
    ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    fig.savefig(HERE / "side_loss.png", dpi=120)
    plt.close(fig)


def alpha_sweep(summary: dict) -> None:
    """Per-draw gain of vertical motion over the default with valkyrie_sea, per alpha."""
    base = RUNS / "alpha" / "default_mc8" / "results.json"
    if not base.exists():
        return
    d = json.loads(base.read_text())["results"][0]["samples_normalized_impulse"]
    out: dict = {"default": d}
    fig, ax = plt.subplots(figsize=(5, 3.2))
    for p in sorted((RUNS / "alpha").glob("vm_alpha*_mc8/results.json")):
        alpha = float(p.parent.name.split("alpha")[1].split("_")[0])
        v = json.loads(p.read_text())["results"][0]["samples_normalized_impulse"]
        g = [100.0 * (b - a) / a for a, b in zip(d, v, strict=True)]
        out[f"alpha_{alpha}"] = {"samples": v, "paired_gain_pct": g, "median_gain_pct": float(np.median(g))}
        ax.plot([alpha] * len(g), g, "o", alpha=0.5, color="tab:blue")
        ax.plot([alpha], [np.median(g)], "k_", ms=20)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("alpha")
    ax.set_ylabel("paired gain per draw (%)")
    ax.set_title("Valkyrie rear, valkyrie_sea, 8 draws (bar: median)", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "alpha_sweep.png", dpi=120)
    plt.close(fig)
    summary["alpha_sweep"] = out


def main() -> None:
    summary: dict = {}
    profiles(summary)
    atlas(summary)
    valkyrie_mc(summary)
    atlas_sensitivity(summary)
    atlas_ball(summary)
    side_loss(summary)
    alpha_sweep(summary)
    (HERE / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
