"""Where the stance foot slips in a walking trial log (issue 17 item 1).

    python experiments/walking/slip_report.py RUN.mcap [--json]

Per stance of a foot (from the tick its MuJoCo normal force exceeds 1 % of the weight, the
harness's ``FOOT_LOADED_SHARE``, to the tick it falls below; stances shorter than 0.1 s,
the touchdown bounce, are skipped): the largest and the net horizontal travel of its sole
centre (the mean of its contact points), split by walking phase (single support, the
double supports before / after it, the final transfer and stand), and in each phase the
mean tangential force MuJoCo applies to the foot, its mean and largest ratio to the
normal force (against MuJoCo's μ = 1.0 and the QP's 0.8), the QP's planned tangential
force (ρ), and, with both feet loaded, the *internal* force: the foot's tangential force
beyond its normal-force share of the two feet's net tangential force (a squeeze between
the feet that moves no CoM and turns no body). The soft-friction creep of MuJoCo is
``v_t = −R f_t / (2 b μ²)`` per pyramid edge pair (steady state of its regularised
constraint; ``experiments/walking/README.md``), so the travel per phase follows the force.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from vhip_wbc.recording.mcap_log import read_trial_log

PHASES = {0: "hold", 1: "transfer", 2: "SS", 3: "DS", 4: "final", 5: "stand"}
LOADED_SHARE = 0.01
MIN_STANCE_S = 0.1


def _internal(own: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Tangential force of foot ``own`` beyond its normal-force share of the net (N)."""
    net = own + other
    share = own[:, 2:3] / np.maximum(net[:, 2:3], 1e-9)
    return own[:, :2] - share * net[:, :2]


def report(path: Path) -> list[dict]:
    log = read_trial_log(path)
    t = log.time_s
    c = log.channels["/contact"]
    f_mj, f_qp, pts = c["mj_forces"], c["qp_forces"], c["points"]
    phase = log.channels["/walking"]["walk_phase"]
    step = log.channels["/walking"]["step_index"]
    weight = float(f_mj[0, :, 2].sum())
    half = f_mj.shape[1] // 2
    feet = (slice(0, half), slice(half, f_mj.shape[1]))
    foot_mj = [f_mj[:, s].sum(axis=1) for s in feet]
    foot_qp = [f_qp[:, s].sum(axis=1) for s in feet]
    sole = [pts[:, s, :2].mean(axis=1) for s in feet]
    rows = []
    for f in (0, 1):
        loaded = foot_mj[f][:, 2] > LOADED_SHARE * weight
        edges = np.flatnonzero(np.diff(np.r_[0, loaded.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if t[b - 1] - t[a] < MIN_STANCE_S:
                continue
            p = sole[f][a:b]
            travel = np.hypot(*(p - p[0]).T)
            ss_steps = step[a:b][phase[a:b] == 2]
            own = int(np.bincount(ss_steps).argmax()) if ss_steps.size else -2  # its own SS
            row = {"foot": "LR"[f], "t_s": [round(float(t[a]), 3), round(float(t[b - 1]), 3)],
                   "single_support": own if ss_steps.size else None,
                   "max_slip_mm": round(1e3 * float(travel.max()), 2),
                   "net_slip_mm": [round(1e3 * float(v), 2) for v in p[-1] - p[0]], "phases": []}
            both = (foot_mj[1 - f][a:b, 2] > LOADED_SHARE * weight)
            seen: list[list] = []
            for k in range(a, b):
                key = PHASES[int(phase[k])]
                if phase[k] in (2, 3) and step[k] != own:  # touchdown early / liftoff late
                    key = f"{key} {'before' if step[k] < own else 'after'}"
                elif phase[k] == 3:
                    key = "DS after"
                if not seen or seen[-1][0] != key:
                    seen.append([key, k, k + 1])
                else:
                    seen[-1][2] = k + 1
            for key, i, j in seen:
                sel = slice(i, j)
                fm, fq = foot_mj[f][sel], foot_qp[f][sel]
                ratio = np.hypot(*fm[:, :2].T) / np.maximum(fm[:, 2], 1e-9)
                two = both[i - a:j - a]
                internal = _internal(foot_qp[f][sel], foot_qp[1 - f][sel])[two]
                d = p[j - a - 1] - p[max(i - a - 1, 0)]
                row["phases"].append({
                    "phase": key, "duration_s": round(float(t[j - 1] - t[i] + (t[1] - t[0])), 3),
                    "slip_mm": [round(1e3 * float(v), 2) for v in d],
                    "f_t_mj_n": [round(float(v), 1) for v in fm[:, :2].mean(axis=0)],
                    "f_t_qp_n": [round(float(v), 1) for v in fq[:, :2].mean(axis=0)],
                    "ft_over_fn_mean": round(float(ratio.mean()), 3),
                    "ft_over_fn_max": round(float(ratio.max()), 3),
                    "internal_qp_n": ([round(float(v), 1) for v in internal.mean(axis=0)]
                                      if len(internal) else None),
                })
            rows.append(row)
    rows.sort(key=lambda r: r["t_s"][0])
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = report(a.log)
    if a.json:
        json.dump(rows, sys.stdout, indent=1)
        return 0
    print("| foot | stance (s) | SS | max slip (mm) | net (mm) | phase: slip x, y (mm) · f_t MuJoCo (N) · "
          "|f_t|/f_n mean/max · internal QP (N) |")
    print("|---|---|---:|---:|---|---|")
    for r in rows:
        ph = "; ".join(
            f"{p['phase']} {p['duration_s']:.2f} s: {p['slip_mm'][0]:+.1f}, {p['slip_mm'][1]:+.1f} · "
            f"({p['f_t_mj_n'][0]:+.0f}, {p['f_t_mj_n'][1]:+.0f}) · {p['ft_over_fn_mean']:.3f}/{p['ft_over_fn_max']:.2f}"
            + (f" · ({p['internal_qp_n'][0]:+.0f}, {p['internal_qp_n'][1]:+.0f})" if p["internal_qp_n"] else "")
            for p in r["phases"])
        print(f"| {r['foot']} | {r['t_s'][0]:.2f}-{r['t_s'][1]:.2f} | {r['single_support']} | {r['max_slip_mm']:.1f} "
              f"| {r['net_slip_mm'][0]:+.1f}, {r['net_slip_mm'][1]:+.1f} | {ph} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
