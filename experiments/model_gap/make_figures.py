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


def main() -> None:
    summary: dict = {}
    profiles(summary)
    atlas(summary)
    valkyrie_mc(summary)
    (HERE / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
