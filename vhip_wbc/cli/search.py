"""``vhip-wbc search``: maximum recoverable push per direction and controller (Fig. 5-1)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from vhip_wbc.exceptions import SearchInputError
from vhip_wbc.search.bisection import Bracket
from vhip_wbc.search.directions import KNOWN_CONTROLLERS, parse_controllers, parse_directions
from vhip_wbc.search.executors import (
    DEFAULT_SCENARIO_LOADER,
    DEFAULT_TRIAL_FN,
    EXECUTORS,
    default_workers,
)
from vhip_wbc.search.results import gains_markdown, results_table
from vhip_wbc.search.session import SearchRequest, execute, prepare

DESCRIPTION = """\
Find, for every push direction and controller, the largest normalized impulse
i = ∫F dt / m (m/s, thesis eq. 5-7) the robot recovers from, by bisection.

Bracket and stopping rule: lo = --min-impulse (assumed recovered; --verify-lower tries
it), hi = --max-impulse is tried first; while hi recovers the bracket moves up
(lo = hi, hi = 2 hi) until --impulse-cap (then status 'capped'). Then
mid = (lo + hi)/2 until hi - lo <= --resolution; the answer is lo, the largest impulse
seen recovered. --rechecks K extra trials at lo*j/(K+1) look for non-monotone outcomes
(a fall below a recovery); any found is reported as non_monotone, never hidden.
The impulses tried depend only on earlier outcomes of the same pair, so results are
the same for any executor and number of workers.

Outputs in --out: trials.jsonl (one fsync'd line per finished trial; --resume re-runs
none of them), search.json, results.json, results.csv, gains.csv, gains.md (percent
change default -> vertical_motion per direction, with the rear/side/front summary;
thesis: +9 %, +4 %, -7 %), polar.png (Fig. 5-1 style), and boundary/<controller>/
d<deg>/ with the MCAP logs of the last recovered and first failed trial of each pair.
"""

EPILOG = """\
examples:
  vhip-wbc search scenarios/valkyrie_scale_push.yaml --directions 0:360:5 \\
      --resolution 0.005 --out runs/fig5-1
  vhip-wbc search S.yaml --directions 0,90,180,270 --controllers default --json
  vhip-wbc search S.yaml --directions 0:360:45 --out runs/x --resume   # after a kill
  vhip-wbc search S.yaml --executor ray --ray-address ray://head:10001 --out runs/y
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "search", help="maximum recoverable push per direction (bisection, Fig. 5-1)",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_search_arguments(p, scenario=True)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (its 'results' list has direction_deg, "
                        "controller, max_normalized_impulse, max_impulse_ns, trials, ...) "
                        "instead of the tables")
    p.add_argument("--save-baseline", type=Path, default=None, metavar="FILE.json",
                   help="also write a regression baseline of this search for "
                        "`vhip-wbc regress` (scenario path stored relative to the repo)")
    p.set_defaults(func=run)


def add_search_arguments(p: argparse.ArgumentParser, *, scenario: bool) -> None:
    """Arguments shared by ``search`` (all) and ``regress`` (how to run, not what)."""
    if scenario:
        p.add_argument("scenario", type=Path, metavar="SCENARIO.yaml",
                       help="trial scenario; the search sets push.direction_deg, "
                            "push.normalized_impulse and controller.type")
        p.add_argument("--set", dest="overrides", action="append", default=[],
                       metavar="KEY=VALUE",
                       help="scenario override, e.g. --set push.duration_s=0.15 (repeatable)")
        p.add_argument("--directions", default="0:360:45", metavar="LIST|RANGE",
                       help="push directions in degrees, 0 = from behind, 90 = from the right, "
                            "180 = front, 270 = left: a list '0,90,180' or a range "
                            "'start:stop:step' with stop excluded, '0:360:5' (default %(default)s)")
        p.add_argument("--controllers", default=",".join(KNOWN_CONTROLLERS), metavar="LIST",
                       help="comma list of %(default)s (default: both)")
        p.add_argument("--resolution", type=float, default=0.01, metavar="M_PER_S",
                       help="stop when the bracket is this narrow, normalized impulse in m/s "
                            "(default %(default)s; 0.01 m/s = 1.27 N s on 127.3 kg)")
        p.add_argument("--min-impulse", type=float, default=0.0, metavar="M_PER_S",
                       help="lower end of the bracket, assumed recovered (default %(default)s)")
        p.add_argument("--max-impulse", type=float, default=1.0, metavar="M_PER_S",
                       help="upper end of the bracket, tried first (default %(default)s)")
        p.add_argument("--impulse-cap", type=float, default=4.0, metavar="M_PER_S",
                       help="the bracket doubles while its top recovers, up to this "
                            "(default %(default)s)")
        p.add_argument("--verify-lower", action="store_true",
                       help="also try --min-impulse instead of assuming it recovers")
        p.add_argument("--rechecks", type=int, default=2, metavar="K",
                       help="extra trials per pair below the answer to detect non-monotone "
                            "outcomes (default %(default)s; 0 = none)")
        p.add_argument("--resume", action="store_true",
                       help="continue the search recorded in --out; finished trials are not "
                            "re-run (the search arguments must be the same)")
        p.add_argument("--out", type=Path, default=None, metavar="DIR",
                       help="output folder (default: search_<scenario name>)")
    else:
        p.add_argument("--out", type=Path, default=None, metavar="DIR",
                       help="where the re-run search writes (default: a temporary folder)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="trials run in parallel (default: the number of cores, here "
                        f"{default_workers()}); 1 runs them in this process")
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local process pool (default) or ray")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="Ray cluster to join (e.g. ray://head:10001 or auto); without it "
                        "--executor ray starts a private local Ray")
    p.add_argument("--no-warm-start", dest="warm_start", action="store_false",
                   help="start every direction's bisection from the full bracket (default: from "
                        "a finished neighbouring direction's answer; the same answers under "
                        "monotone outcomes, fewer trials)")
    p.add_argument("--no-boundary-logs", dest="boundary_logs", action="store_false",
                   help="write no MCAP logs (default: keep the boundary trials' logs)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.add_argument("--trial-fn", default=DEFAULT_TRIAL_FN, metavar="MODULE:FUNCTION",
                   help="advanced: the trial function, importable in workers "
                        "(default %(default)s)")
    p.add_argument("--scenario-loader", default=DEFAULT_SCENARIO_LOADER,
                   metavar="MODULE:FUNCTION", help=argparse.SUPPRESS)


def request_from_args(args: argparse.Namespace) -> SearchRequest:
    bracket = Bracket(resolution=args.resolution, min_normalized_impulse=args.min_impulse,
                      max_normalized_impulse=args.max_impulse,
                      cap_normalized_impulse=args.impulse_cap,
                      verify_lower=args.verify_lower, rechecks=args.rechecks)
    out = args.out or Path(f"search_{args.scenario.stem}")
    return SearchRequest(
        scenario_path=args.scenario,
        overrides=tuple(args.overrides),
        directions_deg=parse_directions(args.directions),
        controllers=parse_controllers(args.controllers),
        bracket=bracket,
        out_dir=out,
        resume=args.resume,
        executor=args.executor,
        workers=args.workers if args.workers is not None else default_workers(),
        ray_address=args.ray_address,
        boundary_logs=args.boundary_logs,
        trial_fn=args.trial_fn,
        scenario_loader=args.scenario_loader,
        warm_start=getattr(args, "warm_start", True),
    )


def warn_non_monotone(records: list[dict]) -> None:
    bad = [r for r in records if r["non_monotone"]]
    for r in bad:
        sys.stderr.write(
            f"warning: non-monotone outcome at {r['direction_deg']:g} deg, {r['controller']}: "
            + ", ".join(f"fell at {f:g} but recovered at {ok:g} m/s" for f, ok in r["inversions"])
            + "\n")


def save_baseline(path: Path, prep, records: list[dict]) -> None:
    import dataclasses

    from vhip_wbc.search.baseline import baseline_document, repo_relative
    from vhip_wbc.search.runner import write_atomic
    from vhip_wbc.search.spec import robot_name

    spec = dataclasses.replace(prep.spec, scenario=repo_relative(prep.request.scenario_path))
    doc = baseline_document(spec, robot_name(prep.base_mapping), prep.request.scenario_loader,
                            records)
    write_atomic(path, json.dumps(doc, indent=2) + "\n")
    sys.stderr.write(f"baseline written to {path}\n")


def run(args: argparse.Namespace) -> int:
    from vhip_wbc.interrupt import report_interrupt, sigterm_as_interrupt
    from vhip_wbc.outputs import check_output_file

    req = request_from_args(args)
    if args.save_baseline is not None:
        if not args.save_baseline.parent.is_dir():
            raise SearchInputError("its folder does not exist", source=str(args.save_baseline))
        check_output_file(args.save_baseline, option="--save-baseline")
    prep = prepare(req)
    try:
        with sigterm_as_interrupt():
            report, doc = execute(prep, progress=not args.quiet)
    except KeyboardInterrupt as exc:
        return report_interrupt(
            "search", exc, f"finished trials are in {req.out_dir / 'trials.jsonl'}; "
            "continue with --resume")
    records = doc["results"]
    warn_non_monotone(records)
    if args.save_baseline is not None:
        save_baseline(args.save_baseline, prep, records)
    if args.json:
        sys.stdout.write(json.dumps({"out": str(req.out_dir), **doc}, indent=2) + "\n")
    else:
        sys.stdout.write(results_table(records))
        if doc["gains"]:
            sys.stdout.write("\n" + gains_markdown(doc["gains"], doc["summary"]))
        sys.stdout.write(
            f"\n{report.trials_run} trials run, {report.trials_reused} reused, "
            f"{report.wall_s:.1f} s; outputs in {req.out_dir}/\n")
    return 0
