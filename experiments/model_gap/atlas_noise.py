"""What velocity noise does to the height law's trigger on the Atlas-like robot (README 2b).

One rear force push (i = 0.30 m/s, between the noisy and the perfect boundary) per velocity
noise magnitude (0, x0.5, x1, x2 of atlas_hydraulic's base 0.03 m/s, 0.03 rad/s, joints
0.1 rad/s; hardware.seed 0) and the whole preset, both controllers: the measured and true ICP error before the
push (its noise against the thresholds 0.03 m to fire and 0.01 m to end HOLD_ZMAX), the
firing time, the phases' times and the outcome.

    PYTHONPATH=$PWD python experiments/model_gap/atlas_noise.py [--impulse 0.30] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from side_loss import analyse_mapping  # noqa: E402

MAGNITUDES: dict[str, float | None] = {"x0": 0.0, "x0.5": 0.5, "x1": 1.0, "x2": 2.0, "preset": None}


def mapping(controller: str, x: float | None, impulse: float) -> dict:
    """The trial; ``x`` None: the whole atlas_hydraulic preset."""
    m = {"robot": "atlas_scale", "motion": "standing",
         "controller": {"type": controller, "z_max_m": 1.17, "zdd_c": 5.0, "jerk_max": 400.0},
         "duration_s": 4.0,
         "push": {"direction_deg": 0, "normalized_impulse": impulse, "duration_s": 0.15, "start_s": 1.0}}
    if x is None:
        m["hardware"] = {"seed": 0, "preset": "atlas_hydraulic"}
    elif x:
        m["hardware"] = {"seed": 0, "sensing": {"base_velocity_noise_mps": 0.03 * x,
                                                "base_angular_velocity_noise_radps": 0.03 * x,
                                                "joint_velocity_noise_radps": 0.1 * x}}
    return m


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--impulse", type=float, default=0.30)
    ap.add_argument("--controllers", default="vertical_motion,default")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    rows = []
    for name, x in MAGNITUDES.items():
        for c in a.controllers.split(","):
            r = analyse_mapping(mapping(c, x, a.impulse))
            r["variant"] = f"velocity_noise_{name}"
            rows.append(r)
            print(f"{name:5s} {c:16s} {'REC ' if r['recovered'] else 'FALL'} {r['reason']:14s} "
                  f"icp err rms before push meas {r['pre_push_icp_error_measured_rms_m']:.4f} "
                  f"true {r['pre_push_icp_error_true_rms_m']:.4f} fire {r['fire_s']} fires {r['fires']} "
                  f"hold {r['hold_zmax_s']} return {r['return_s']} zmax {r['max_com_height_m']:.3f} "
                  f"end {r['t_end_s']:.2f}", flush=True)
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
