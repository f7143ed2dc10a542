"""Default vs vertical-motion controller on equal rear pushes (thesis Fig. 5-2 and 5-3).

Runs valkyrie_scale standing trials from behind for both controllers at two impulses —
``--low`` (near the default's limit, both recover: the thesis used 0.271 m/s) and
``--high`` (above it: the thesis used 0.295 m/s, where the default diverges and the
vertical motion recovers) — logs them to MCAP, draws the phase plot and the time
responses with ``vhip_wbc.recording.plots``, and measures the area the sagittal phase
curve (x − x0, ẋ) encloses for each trial (shoelace formula on the closed curve).

    python experiments/standing_comparison/compare.py --low 0.30 --high 0.35
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from vhip_wbc.recording.plots import load_plot_trials, plot_phase, plot_time_responses
from vhip_wbc.recording.trial_log import read_trial_recording
from vhip_wbc.scenario import load_scenario
from vhip_wbc.trial import run_trial

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SCENARIO = ROOT / "scenarios" / "valkyrie_rear_default.yaml"


def phase_area(path: Path) -> float:
    """Area (m²/s) enclosed by the sagittal phase curve, closed back to its start."""
    com = read_trial_recording(path).channels["/com"]
    x = com["position"][:, 0] - com["position"][0, 0]
    v = com["velocity"][:, 0]
    return float(0.5 * abs(np.dot(x, np.roll(v, -1)) - np.dot(v, np.roll(x, -1))))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--low", type=float, default=0.30, help="impulse both controllers recover (m/s)")
    ap.add_argument("--high", type=float, default=0.35, help="impulse above the default's limit (m/s)")
    ap.add_argument("--out", type=Path, default=HERE)
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        logs = []
        for impulse in (args.low, args.high):
            for ctrl in ("default", "vertical_motion"):
                sc = load_scenario(SCENARIO, [f"controller.type={ctrl}", f"push.normalized_impulse={impulse}",
                                              "sim.early_stop=false"])
                r = run_trial(sc, out_dir=Path(tmp), log=True)
                logs.append(Path(r.mcap))
                rows.append({"controller": ctrl, "normalized_impulse": impulse, "recovered": r.recovered,
                             "reason": r.reason, "phase_area_m2ps": phase_area(Path(r.mcap)),
                             "max_com_height_m": r.max_com_height_m, "bang_up_s": r.bang_up_s,
                             "bang_down_s": r.bang_down_s, "max_icp_error_m": r.max_icp_error_m,
                             "energy_j": r.energy_j, "sim_s": r.sim_s})
        trials = load_plot_trials(logs)
        plot_phase(trials, args.out / "phase.png")
        plot_time_responses(load_plot_trials(logs[:2]), args.out / "time_response.png")
    (args.out / "results.json").write_text(json.dumps(rows, indent=1) + "\n")
    for r in rows:
        print(f"{r['controller']:<16} i={r['normalized_impulse']:.3f}  {r['reason']:<13} "
              f"phase area {r['phase_area_m2ps'] * 1e3:7.3f}e-3  z_max {r['max_com_height_m']:.4f} m  "
              f"energy {r['energy_j']:.0f} J")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
