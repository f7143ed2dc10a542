"""``vhip-wbc replay``: a Rerun recording of one or more trial logs (issue 6)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DESCRIPTION = """\
Replay trial logs (.mcap, written by `vhip-wbc trial` unless --no-log, and by searches) in Rerun.

Everything comes from the logs: the robot model is compiled from the MJCF stored in
each log's metadata, so a log replays without the robot files. On the `sim_time`
timeline the recording shows:
  3D   the robot's geoms posed every tick and the floor; the CoM (yellow), the ICP
       (red) and its reference (pink), the desired (green) and measured (cyan) CoP,
       the support polygon, the pendulum line from the CoP to the CoM and the push as
       an arrow ending at its point of application;
  plots  the rows of thesis Fig. 5-3: linear momentum rates l_x and l_z (desired dim,
       achieved bright), CoM height with z0 and z_max, ICP error, CoP x, height-law
       phase, ankle, knee and hip pitch torques.
Several logs appear side by side (one 3D view each) and overlaid in the plots:
default in light grey (the thesis's black, on a dark viewer) and vertical motion blue.

Without --save a Rerun viewer is spawned; with --save the recording is written to an
.rrd file (no display needed) that `rerun FILE.rrd` opens later.
A missing, truncated or foreign log is reported in one line, exit code 2.
"""

EPILOG = """\
examples:
  vhip-wbc replay runs/valkyrie_scale_default_0deg_0.271_ab12cd34ef56.mcap
  vhip-wbc replay runs/*default_0deg_0.271*.mcap runs/*vertical_motion_0deg_0.271*.mcap \\
      --save runs/compare_0.271.rrd
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "replay", help="replay trial logs in Rerun (robot, CoM/ICP/CoP, Fig. 5-3 plots)",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("logs", nargs="+", type=Path, metavar="RUN.mcap",
                   help="trial logs; several are shown side by side")
    p.add_argument("--save", type=Path, metavar="OUT.rrd",
                   help="write the recording to this .rrd file instead of opening a viewer")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from vhip_wbc.recording.rerun_replay import save_replay, show_replay

    if args.save is not None:
        out = save_replay(args.logs, args.save)
        sys.stdout.write(f"wrote {out} ({len(args.logs)} trial log(s))\n")
    else:
        show_replay(args.logs)
    return 0
