"""Start-up of the local pool's workers: CPU and wall time to a first trial.

    python experiments/speed/pool_startup.py [--runs 3]
    PYTHONPATH=/tmp/base python experiments/speed/pool_startup.py   # another checkout

Makes ``LocalPoolExecutor(2)``, submits one 10-tick trial and reports the wall time from
making the pool to the result, the CPU time the worker that ran it spent since it started
(``time.process_time()`` in the worker: a spawned worker's imports and numba's cache load
are in it, a forked worker's are not) and, with the fork server, the fork server's CPU time
(its preload, paid once per process). One trial at a time: one core busy.
"""

from __future__ import annotations

import argparse
import os
import time

MAPPING = {"robot": "valkyrie_scale", "motion": "standing", "controller": {"type": "default"},
           "duration_s": 0.02}


def cpu_trial(mapping: dict, source: str, out_dir, log: bool) -> dict:
    """The default trial, then this worker's CPU time since it started."""
    from vhip_wbc.trial import run_scenario_mapping

    result = run_scenario_mapping(mapping, source=source, out_dir=out_dir, log=log)
    return {"worker_cpu_s": time.process_time(), "recovered": result["recovered"]}


def _cpu_of(pid: int) -> float:
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def once() -> str:
    from vhip_wbc.search.executors import LocalPoolExecutor, TrialTask

    t0 = time.perf_counter()
    ex = LocalPoolExecutor(2)
    ex.submit("a", TrialTask("pool_startup:cpu_trial", dict(MAPPING), "<pool start-up>", None, False))
    ((_, r),) = ex.wait()
    wall = time.perf_counter() - t0
    server = None
    try:
        from multiprocessing import forkserver

        pid = forkserver._forkserver._forkserver_pid  # noqa: SLF001 - measurement only
        server = _cpu_of(pid) if pid else None
    except (ImportError, AttributeError, OSError):
        pass
    ex.close()
    extra = "" if server is None else f"; fork server CPU {server:.2f} s (once)"
    return f"first result {wall:.2f} s after making the pool; worker CPU {r['worker_cpu_s']:.2f} s{extra}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1, help="fresh processes, one after the other")
    args = ap.parse_args()
    if args.runs == 1:
        print(f"load {os.getloadavg()[0]:.2f}: {once()}")
        return
    import subprocess
    import sys

    for _ in range(args.runs):
        subprocess.run([sys.executable, __file__], check=True)


if __name__ == "__main__":
    main()
