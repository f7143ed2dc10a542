"""Trial wall time with and without the MCAP log (issue 4: logging should add ≤ 10 %).

Alternates logged and unlogged runs of the same 4 s valkyrie_scale rear-push trial
(vertical-motion controller, early stop off so every run simulates 4 s), and prints
the medians and their ratio. Run it on an otherwise idle machine:

    python experiments/bench_logging.py [--repeats 5] [--set robot=talos]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from vhip_wbc.scenario import load_scenario
from vhip_wbc.trial import run_trial

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scenario override, e.g. --set robot=talos (repeatable)")
    args = ap.parse_args()
    sc = load_scenario(ROOT / "scenarios/valkyrie_rear_vertical.yaml", ["sim.early_stop=false", *args.set])
    run_trial(sc)  # warm-up
    plain, logged = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            plain.append(run_trial(sc).wall_s)
            logged.append(run_trial(sc, out_dir=Path(tmp), log=True).wall_s)
    a, b = statistics.median(plain), statistics.median(logged)
    print(f"trial without log: median {a:.3f} s; with MCAP log: median {b:.3f} s; "
          f"logging adds {100 * (b / a - 1):+.1f} % ({args.repeats} runs each)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
