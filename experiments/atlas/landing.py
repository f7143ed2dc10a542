"""Issue 9 (c): landing trials (thesis 7-1-1, "a human landing after a long jump").

atlas_scale starts with its CoM ``--offset`` m ahead of the nominal posture (beyond the toe
line, which is 0.13 m ahead of the nominal CoM) and moving back toward the feet at the
speed s (``initial.com_velocity_mps = [-s, 0]``): at constant height it needs
s ≥ ω·(x_c − x_toe) to come back over the base, so too slow a return tips it forward.
The quantity reported is the largest *outward* initial CoM velocity u = −s each controller
recovers (bisection on s, one trial at a time), and the CoM height traces of both
controllers at a speed that only the vertical-motion controller recovers.

    python experiments/atlas/landing.py            # ~25 trials of 3 s, ~2 min
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from vhip_wbc.recording.trial_log import read_trial_recording  # noqa: E402
from vhip_wbc.scenario import parse_scenario  # noqa: E402
from vhip_wbc.trial import run_trial  # noqa: E402

HERE = Path(__file__).parent


def mapping(controller: str, offset: float, speed: float, zdd_c: float) -> dict:
    return {"robot": "atlas_scale", "duration_s": 3.0,
            "controller": {"type": controller, "z_max_m": 1.17, "zdd_c": zdd_c},
            "initial": {"com_offset_m": [offset, 0.0], "com_velocity_mps": [-speed, 0.0]}}


def trial(controller, offset, speed, zdd_c, log_name=None):
    sc = parse_scenario(mapping(controller, offset, speed, zdd_c), source="landing")
    r = run_trial(sc, out_dir=HERE / "landing_logs", log=log_name is not None,
                  log_name=log_name)
    print(f"  {controller:16s} s={speed:.4f}: {r.reason:12s} z_min={r.min_com_height_m:.3f}"
          f" E={r.energy_j:.0f} J", flush=True)
    return r


def smallest_recovered_speed(controller, offset, lo, hi, res, zdd_c):
    """Bisection: ``hi`` recovered, ``lo`` not (checked first); returns (lo, hi, trials)."""
    runs = []
    for s in (hi, lo):
        r = trial(controller, offset, s, zdd_c)
        runs.append((s, r.recovered, r.min_com_height_m, r.energy_j))
    if not runs[0][1] or runs[1][1]:
        return None, None, runs
    while hi - lo > res:
        mid = 0.5 * (lo + hi)
        r = trial(controller, offset, mid, zdd_c)
        runs.append((mid, r.recovered, r.min_com_height_m, r.energy_j))
        if r.recovered:
            hi = mid
        else:
            lo = mid
    return lo, hi, runs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--offset", type=float, default=0.20)
    ap.add_argument("--lo", type=float, default=0.10)
    ap.add_argument("--hi", type=float, default=0.30)
    ap.add_argument("--resolution", type=float, default=0.005)
    ap.add_argument("--zdd-c", type=float, default=5.0)
    args = ap.parse_args()
    out = {"offset_m": args.offset, "zdd_c": args.zdd_c, "controllers": {}}
    for c in ("default", "vertical_motion"):
        print(c, flush=True)
        lo, hi, runs = smallest_recovered_speed(c, args.offset, args.lo, args.hi,
                                                args.resolution, args.zdd_c)
        out["controllers"][c] = {
            "smallest_recovered_speed_mps": hi, "largest_failed_speed_mps": lo,
            "largest_recovered_outward_velocity_mps": None if hi is None else -hi,
            "trials": [{"speed_mps": s, "recovered": ok, "min_com_height_m": z, "energy_j": e}
                       for s, ok, z, e in runs]}
    d, v = out["controllers"]["default"], out["controllers"]["vertical_motion"]
    show = None
    if d["smallest_recovered_speed_mps"] and v["smallest_recovered_speed_mps"]:
        show = 0.5 * (v["smallest_recovered_speed_mps"] + d["smallest_recovered_speed_mps"])
    out["shown_speed_mps"] = show
    if show is not None:
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
        for c, color in (("default", "k"), ("vertical_motion", "tab:blue")):
            r = trial(c, args.offset, show, args.zdd_c, log_name=f"landing_{c}")
            out["controllers"][c]["shown"] = {"recovered": r.recovered, "reason": r.reason,
                                              "min_com_height_m": r.min_com_height_m,
                                              "energy_j": r.energy_j}
            log = read_trial_recording(Path(r.mcap))
            com = log.channels["/com"]["position"]
            lab = f"{c} ({r.reason})"
            ax[0].plot(log.time_s, com[:, 2], color=color, label=lab)
            ax[1].plot(com[:, 0], log.channels["/com"]["velocity"][:, 0], color=color, label=lab)
        ax[0].axhline(1.10, ls=":", color="gray")
        ax[0].set(xlabel="t (s)", ylabel="CoM height z (m)",
                  title=f"landing: x_c0 = +{args.offset} m, ẋ_c0 = {-show:.3f} m/s")
        ax[1].set(xlabel="CoM x (m)", ylabel="CoM ẋ (m/s)", title="phase plot")
        ax[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(HERE / "landing.png", dpi=110)
    (HERE / "landing.json").write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps({k: (v2.get("smallest_recovered_speed_mps") if isinstance(v2, dict)
                          else v2) for k, v2 in out["controllers"].items()}))


if __name__ == "__main__":
    main()
