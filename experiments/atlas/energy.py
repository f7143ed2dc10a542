"""Issue 9 (d): actuator energy ∫Σ|τ q̇|dt of default vs vertical motion at equal pushes.

    python experiments/atlas/energy.py     # 12 trials of <= 4 s, writes energy.json
"""

from __future__ import annotations

import json
from pathlib import Path

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import run_trial

HERE = Path(__file__).parent
CONTROLLERS = {
    "default": {"type": "default"},
    "vertical_motion z̈_c 5, jerk 80": {"type": "vertical_motion", "z_max_m": 1.17, "zdd_c": 5.0},
    "vertical_motion z̈_c 5, jerk 400": {"type": "vertical_motion", "z_max_m": 1.17,
                                         "zdd_c": 5.0, "jerk_max": 400.0},
    "vertical_motion z̈_c 2.4": {"type": "vertical_motion", "z_max_m": 1.17, "zdd_c": 2.4},
}
PUSHES = {
    "ball 2.54 m (Eq. 5-12: 44.8 N s)": {"kind": "ball", "direction_deg": 0, "mass_kg": 13.6,
                                         "rope_m": 6.12, "release_offset_m": 2.54},
    "force i = 0.20 m/s": {"direction_deg": 0, "normalized_impulse": 0.20, "duration_s": 0.15},
    "force i = 0.25 m/s": {"direction_deg": 0, "normalized_impulse": 0.25, "duration_s": 0.15},
}


def main() -> None:
    out = []
    for pname, push in PUSHES.items():
        for cname, ctrl in CONTROLLERS.items():
            # no early stop: every trial integrates the same 4 s
            sc = parse_scenario({"robot": "atlas_scale", "duration_s": 4.0, "controller": ctrl,
                                 "push": push, "sim": {"early_stop": False}})
            r = run_trial(sc)
            peak = r.peak_torque_nm or {}
            row = {"push": pname, "controller": cname, "recovered": r.recovered,
                   "reason": r.reason, "impulse_ns": r.impulse_ns, "energy_j": r.energy_j,
                   "sim_s": r.sim_s, "max_com_height_m": r.max_com_height_m,
                   "peak_ankle_pitch_nm": max(v for k, v in peak.items() if "ankle_pitch" in k),
                   "peak_knee_pitch_nm": max(v for k, v in peak.items() if "knee_pitch" in k)}
            out.append(row)
            print(json.dumps(row), flush=True)
    (HERE / "energy.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
