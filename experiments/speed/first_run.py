"""The README quick start's search on a fresh numba cache (a new machine's first run) and again
on the cache it filled (every later run), for one or more checkouts, interleaved.

    python experiments/speed/first_run.py [--pythonpath OTHER_CHECKOUT ...] [--rounds 2] [--workers 2]

Per checkout and round: ``python -m vhip_wbc search scenarios/valkyrie_rear_default.yaml
--directions 0,90,180,270 --resolution 0.02 --out <tmp>`` (the README's first line, without the
pip install) run in the checkout with ``NUMBA_CACHE_DIR`` a new empty folder ("first"), then the
same command on that cache ("warm"). Reported: the command's wall time, the search's own time
(its last line: "N trials run, ... T s"), the CPU (user + sys) of the whole process tree (this
script makes itself the child subreaper (Linux ``prctl``), so the fork server and the pool's
workers, which the search does not wait for, are reaped here and counted in
``RUSAGE_CHILDREN``), the trial count, and the 1-min load average after the run (the machine is
shared: wall times move with the load; compare the CPU). ``results.csv`` of every run is
compared with the first one's (the answers must not depend on the cache).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMAND = ["-m", "vhip_wbc", "search", "scenarios/valkyrie_rear_default.yaml", "--directions", "0,90,180,270",
           "--resolution", "0.02"]


def _become_subreaper() -> None:
    """Orphaned descendants (the search's fork server, its workers) become our children."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(36, 1, 0, 0, 0) != 0:  # PR_SET_CHILD_SUBREAPER
        sys.exit("prctl(PR_SET_CHILD_SUBREAPER) failed: the CPU of the pool would not be counted")


def _reap_all() -> None:
    while True:
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            return


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(checkout: str, cache: str, workers: int | None) -> dict:
    out = tempfile.mkdtemp(prefix="first_run_out_")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=checkout)
    args = [sys.executable, *COMMAND, "--out", out] + (["--workers", str(workers)] if workers else [])
    c0, w0 = _children_cpu(), time.perf_counter()
    proc = subprocess.run(args, cwd=checkout, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - w0
    _reap_all()  # the fork server exits when the search has gone; its workers before it
    cpu = _children_cpu() - c0
    if proc.returncode != 0:
        sys.exit(proc.stderr[-3000:])
    m = re.search(r"(\d+) trials run, (\d+) reused, ([0-9.]+) s", proc.stdout)
    csv = (Path(out) / "results.csv").read_text()
    shutil.rmtree(out, ignore_errors=True)
    return {"wall_s": wall, "cpu_s": cpu, "search_s": float(m.group(3)) if m else float("nan"),
            "trials": int(m.group(1)) if m else -1, "load": os.getloadavg()[0], "csv": csv}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pythonpath", action="append", default=[], help="another checkout (repeatable)")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None, help="default: the search's own (the cores)")
    a = ap.parse_args()
    _become_subreaper()
    checkouts = [str(Path(__file__).resolve().parents[2])] + [str(Path(p).resolve()) for p in a.pythonpath]
    print(f"load before {os.getloadavg()[0]:.2f}")
    print(f"{'checkout':40s} {'round':>5s} {'run':>5s} {'wall s':>7s} {'search s':>8s} {'CPU s':>6s} "
          f"{'trials':>6s} {'load':>5s}")
    first_csv = None
    for r in range(a.rounds):
        for co in checkouts:
            cache = tempfile.mkdtemp(prefix="first_run_cache_")
            try:
                for kind in ("first", "warm"):
                    res = run(co, cache, a.workers)
                    first_csv = first_csv or res["csv"]
                    same = "" if res["csv"] == first_csv else "  results.csv DIFFERS"
                    print(f"{co[-40:]:40s} {r + 1:5d} {kind:>5s} {res['wall_s']:7.1f} {res['search_s']:8.1f} "
                          f"{res['cpu_s']:6.1f} {res['trials']:6d} {res['load']:5.2f}{same}", flush=True)
            finally:
                shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
