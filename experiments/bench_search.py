"""Search benchmark (issue 13 item 4): wall time, trials/s and trials per pair of the users' main job.

    python experiments/bench_search.py                 # quick start, then the full polar
    python experiments/bench_search.py --only quick    # the README's quick start only
    python experiments/bench_search.py --warm-start    # bisections started from neighbours
    python experiments/bench_search.py --no-shared-prefix   # every trial from t = 0
    python experiments/bench_search.py --only regress  # the CI regression check

* ``quick``: the README's quick start, ``vhip-wbc search scenarios/valkyrie_rear_default.yaml
  --directions 0,90,180,270 --resolution 0.02`` (4 directions × 2 controllers);
* ``full``: the full standing polar of experiments/search/README.md, 72 directions × 2
  controllers at 0.005 m/s in [0, 0.6] m/s, one re-check, 2 workers;
* ``regress``: ``vhip-wbc regress experiments/baselines/valkyrie_scale.json`` (the CI check).

Each runs in a fresh temporary folder through the CLI (``python -P -m vhip_wbc search``, a
child process: imports, pool start-up and numba's cache load included) without boundary
logs; ``-P`` so that the package comes from ``PYTHONPATH`` or the installation, not from
the current folder (``PYTHONPATH=/tmp/base python experiments/bench_search.py`` measures
another checkout). It also prints the CPU seconds reported for the child process tree
(``RUSAGE_CHILDREN``); on this machine it came out equal for two checkouts whose trials
differ 1.5x in CPU time, so do not use it as the speed measure.
The machine is shared: the 1-minute load average before and after is printed with
the numbers; compare runs with ``experiments/bench_instructions.py`` for the tick itself.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "scenarios/valkyrie_rear_default.yaml"
BASELINE = "experiments/baselines/valkyrie_scale.json"
JOBS = {
    "regress": [],
    "quick": ["--directions", "0,90,180,270", "--resolution", "0.02"],
    "full": ["--directions", "0:360:5", "--resolution", "0.005", "--max-impulse", "0.6", "--rechecks", "1"],
}


def run_job(name: str, workers: int, warm_start: bool, share_prefix: bool = True) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"bench_search_{name}_") as tmp:
        out = Path(tmp) / "out"
        if name == "regress":
            cmd = [sys.executable, "-P", "-m", "vhip_wbc", "regress", BASELINE, "--workers", str(workers),
                   "--quiet", "--json", "--out", str(out)]
        else:
            cmd = [sys.executable, "-P", "-m", "vhip_wbc", "search", SCENARIO, *JOBS[name], "--workers",
                   str(workers), "--no-boundary-logs", "--quiet", "--json", "--out", str(out)]
        if warm_start:
            cmd.append("--warm-start")
        if not share_prefix:
            cmd.append("--no-shared-prefix")
        load0 = os.getloadavg()[0]
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
        if proc.returncode != 0:
            raise SystemExit(f"{name}: exit {proc.returncode}\n{proc.stderr[-3000:]}")
        doc = json.loads(proc.stdout)
    if name == "regress":  # its comparison document: rows, trials, wall_s
        results = [{"direction_deg": r["direction_deg"], "controller": r["controller"],
                    "max_normalized_impulse": r["now"]} for r in doc["rows"]]
        doc = {"results": results, "stats": {"trials_run": doc["trials"], "wall_s": doc["wall_s"]}}
    results = doc["results"]
    trials = int(doc["stats"]["trials_run"])
    return {
        "job": name,
        "warm_start": warm_start,
        "share_prefix": share_prefix,
        "workers": workers,
        "pairs": len(results),
        "trials": trials,
        "trials_per_pair": trials / max(1, len(results)),
        "wall_s": wall,
        "search_wall_s": float(doc["stats"]["wall_s"]),
        "trials_per_s": trials / wall,
        "cpu_s": cpu,
        "cpu_s_per_trial": cpu / max(1, trials),
        "load_before": load0,
        "load_after": os.getloadavg()[0],
        "answers": {f"{r['direction_deg']:g}/{r['controller']}": r["max_normalized_impulse"] for r in results},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=sorted(JOBS), action="append", default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--warm-start", dest="warm_start", action="store_true")
    ap.add_argument("--no-shared-prefix", dest="share_prefix", action="store_false")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows (with every answer) here")
    args = ap.parse_args()
    rows = []
    for name in args.only or ["quick", "full"]:
        row = run_job(name, args.workers, args.warm_start, args.share_prefix)
        rows.append(row)
        print(f"{name:7s} warm={row['warm_start']!s:5s} shared={row['share_prefix']!s:5s} "
              f"workers={row['workers']} pairs={row['pairs']:4d} "
              f"trials={row['trials']:5d} trials/pair={row['trials_per_pair']:.2f} wall={row['wall_s']:.1f} s "
              f"trials/s={row['trials_per_s']:.2f} cpu={row['cpu_s']:.1f} s ({row['cpu_s_per_trial']:.2f} s/trial) "
              f"load={row['load_before']:.1f}->{row['load_after']:.1f}",
              flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
