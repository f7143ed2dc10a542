"""``vhip-wbc plot``: thesis-style PNGs from trial logs and search results."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from vhip_wbc.exceptions import LogFileError

KINDS = ("phase", "time", "polar")
FILES = {"phase": "phase.png", "time": "time_response.png", "polar": "polar.png"}

DESCRIPTION = """\
Draw the thesis's figures as PNG files in --out:

  phase.png          Fig. 5-2: sagittal CoM phase plot, x - x(0) [m] against xdot [m/s],
                     one curve per log; per controller the smallest push solid, larger
                     pushes dotted (the thesis compares i = 0.271 and 0.295 m/s).
  time_response.png  Fig. 5-3: time from the push start; left column linear momentum
                     rates l_x, l_z (desired dashed, achieved solid), angular momentum
                     rate k_y, pelvis and torso pitch, CoM height with z0 and z_max,
                     ICP error; right column ankle, knee, hip and back pitch torques
                     (left leg), CoP x (desired dashed, measured solid), height phase.
  polar.png          Fig. 5-1: maximum recoverable normalized impulse per push
                     direction, from the results.json of `vhip-wbc search` (0 deg =
                     push from behind, at the top).

Default controller in black, vertical motion in blue, as in the thesis. Logs (.mcap)
give phase and time plots, --results files the polar plot; --only picks some.
A missing, truncated or foreign log or results file: one line, exit code 2.
"""

EPILOG = """\
examples:
  vhip-wbc plot runs/*_0deg_0.271_*.mcap runs/*_0deg_0.295_*.mcap --out figures/
  vhip-wbc plot --results runs/fig5-1/results.json --out figures/
  vhip-wbc plot A.mcap B.mcap --only time --window 1.5 --out figures/ --json
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plot", help="thesis-style PNGs: phase (Fig. 5-2), time responses (5-3), polar (5-1)",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("logs", nargs="*", type=Path, metavar="RUN.mcap",
                   help="trial logs for the phase and time-response plots")
    p.add_argument("--results", type=Path, action="append", default=[], metavar="results.json",
                   help="search results for the polar plot (repeatable)")
    p.add_argument("--out", type=Path, default=Path("figures"),
                   help="output folder (default: figures/)")
    p.add_argument("--only", choices=KINDS, action="append", metavar="KIND",
                   help=f"draw only this figure ({', '.join(KINDS)}; repeatable)")
    p.add_argument("--window", type=float, default=2.0, metavar="S",
                   help="time-response length after the push start, s (default 2.0)")
    p.add_argument("--json", action="store_true",
                   help='print one JSON object {"written": {KIND: PATH}} instead of lines')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from vhip_wbc.recording import plots

    kinds = list(dict.fromkeys(args.only)) if args.only else [
        *(["phase", "time"] if args.logs else []), *(["polar"] if args.results else [])]
    if not kinds:
        raise LogFileError("nothing to plot: give trial logs (.mcap) and/or --results FILE")
    if any(k in ("phase", "time") for k in kinds) and not args.logs:
        raise LogFileError("the phase and time plots need trial logs (.mcap)")
    if "polar" in kinds and not args.results:
        raise LogFileError("the polar plot needs --results results.json")
    if not args.window > 0:
        raise LogFileError(f"--window must be > 0 s, got {args.window}")
    from vhip_wbc.outputs import check_output_dir

    check_output_dir(args.out)  # before the logs are read and the figures drawn
    trials = plots.load_plot_trials(args.logs) if args.logs else []
    written: dict[str, Path] = {}
    for kind in kinds:
        path = args.out / FILES[kind]
        if kind == "phase":
            written[kind] = plots.plot_phase(trials, path)
        elif kind == "time":
            written[kind] = plots.plot_time_responses(trials, path, window_s=args.window)
        else:
            written[kind] = plots.plot_polar_results(args.results, path)
    if args.json:
        sys.stdout.write(json.dumps({"written": {k: str(p) for k, p in written.items()}}) + "\n")
        return 0
    for p in written.values():
        sys.stdout.write(f"wrote {p}\n")
    return 0
