"""Does the early stop of standing trials change any search result? And what does it save?

Runs the same search twice — ``sim.early_stop=false`` (every trial simulated to its full
duration) and ``true`` (the default) — on 8 directions × both controllers, compares every
pair's maximum recoverable impulse and trial count, and reports the wall times.

    python experiments/bench_early_stop.py [--directions 0:360:45] [--resolution 0.02]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def search(out: Path, early: bool, directions: str, resolution: float, workers: int) -> tuple[dict, float, float]:
    cmd = [sys.executable, "-m", "vhip_wbc", "search", str(ROOT / "scenarios/valkyrie_rear_default.yaml"),
           "--directions", directions, "--resolution", str(resolution), "--workers", str(workers),
           "--out", str(out), "--no-boundary-logs", "--quiet", "--json",
           "--set", f"sim.early_stop={'true' if early else 'false'}"]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    sim_s = sum(json.loads(line)["result"]["sim_s"] for line in (out / "trials.jsonl").open())
    return json.loads(res.stdout), wall, sim_s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--directions", default="0:360:45")
    ap.add_argument("--resolution", type=float, default=0.02)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        plain, t_plain, s_plain = search(Path(tmp) / "plain", False, args.directions, args.resolution,
                                         args.workers)
        early, t_early, s_early = search(Path(tmp) / "early", True, args.directions, args.resolution,
                                         args.workers)
    key = lambda r: (r["direction_deg"], r["controller"])  # noqa: E731
    a = {key(r): r for r in plain["results"]}
    b = {key(r): r for r in early["results"]}
    diffs = [k for k in a if (a[k]["max_normalized_impulse"], a[k]["trials"]) !=
             (b[k]["max_normalized_impulse"], b[k]["trials"])]
    print(f"pairs: {len(a)}; differing results: {len(diffs)} {diffs}")
    print(f"simulated: plain {s_plain:.1f} s, early stop {s_early:.1f} s, ratio {s_plain / s_early:.2f}x")
    print(f"wall (machine load dependent): plain {t_plain:.1f} s, early stop {t_early:.1f} s")
    return 1 if diffs else 0


if __name__ == "__main__":
    raise SystemExit(main())
