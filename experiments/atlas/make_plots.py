"""Plots and tables of experiments/atlas from the committed search outputs (no trial runs).

    python experiments/atlas/make_plots.py   # ball.png, z0_gain.png, summary.json
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).parent
COLORS = {"default": "k", "vertical_motion": "tab:blue"}


def trials(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]


def results(folder: Path) -> dict[str, dict]:
    doc = json.loads((folder / "results.json").read_text())
    return {r["controller"]: r for r in doc["results"]}


def ball() -> dict:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    out = {}
    for ax, zdd in zip(axes, ("5.0", "2.4"), strict=True):
        folder = HERE / f"ball_zddc{zdd}"
        res = results(folder)
        out[zdd] = {c: {"max_release_offset_m": r["max_normalized_impulse"],
                        "max_impulse_ns": r["max_impulse_ns"],
                        "boundary_energy_j": r["boundary_energy_j"]} for c, r in res.items()}
        for t in trials(folder):
            c, r = t["controller"], t["result"]
            ax.scatter(t["normalized_impulse"], r["impulse_ns"], color=COLORS[c],
                       marker="o" if t["recovered"] else "x",
                       facecolors=COLORS[c] if t["recovered"] else None)
        for c, r in res.items():
            ax.axvline(r["max_normalized_impulse"], color=COLORS[c], ls="--",
                       label=f"{c}: {r['max_normalized_impulse']:.2f} m, "
                             f"{r['max_impulse_ns']:.1f} N s")
        ax.axvline(2.54, color="gray", ls=":", label="thesis l_ball 2.54 m")
        ax.set(xlabel="release offset l_ball (m)", title=f"atlas_scale ball, z̈_c = {zdd} m/s²")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("measured impulse ∫F dt (N s)  (o recovered, x fell)")
    fig.tight_layout()
    fig.savefig(HERE / "ball.png", dpi=110)
    return out


def z0_sweep() -> dict:
    out = {}
    z0s = ("1.05", "1.07", "1.10", "1.12")
    for z0 in z0s:
        base = results(HERE / f"z0_{z0}")
        row = {"default": base["default"]["max_normalized_impulse"],
               "vertical_motion_jerk80": base["vertical_motion"]["max_normalized_impulse"],
               "energy_default_j": base["default"]["boundary_energy_j"],
               "energy_vm_jerk80_j": base["vertical_motion"]["boundary_energy_j"]}
        j400 = HERE / f"z0_{z0}_jerk400"
        if (j400 / "results.json").exists():
            r = results(j400)["vertical_motion"]
            row["vertical_motion_jerk400"] = r["max_normalized_impulse"]
            row["energy_vm_jerk400_j"] = r["boundary_energy_j"]
            row["max_com_height_vm_jerk400_m"] = r["max_com_height_m"]
        for k in ("vertical_motion_jerk80", "vertical_motion_jerk400"):
            if row.get(k) is not None:
                row[k.replace("vertical_motion", "gain_pct")] = 100 * (row[k] / row["default"] - 1)
        out[z0] = row
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    x = [float(z) for z in z0s]
    for k, style in (("gain_pct_jerk80", "o-"), ("gain_pct_jerk400", "s-")):
        y = [out[z].get(k) for z in z0s]
        if all(v is not None for v in y):
            ax.plot(x, y, style, label=f"vertical motion, {k.split('_')[-1]} m/s³")
    ax.axhspan(6, 10, color="tab:green", alpha=0.2, label="thesis sim 6-10 % (5-2-3)")
    ax.axhline(0, color="k", lw=0.5)
    ax.set(xlabel="initial CoM height z0 (m)", ylabel="gain in max rear impulse (%)",
           title="atlas_scale, z_max 1.17, z̈_c 5.0")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "z0_gain.png", dpi=110)
    return out


def main() -> None:
    summary = {"ball": ball(), "z0_sweep": z0_sweep()}
    (HERE / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
