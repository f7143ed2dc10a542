"""Instructions per control tick of the trial loop, counted by valgrind's callgrind.

Wall-clock benchmarks on this 2-core VM vary by up to 2x with the load of other jobs;
instruction counts do not. This runs the same unpushed stand for two durations under
``valgrind --tool=callgrind`` and reports (I(long) − I(short)) / (ticks(long) − ticks(short)):
the loop's cost per 2 ms tick, imports and set-up cancelled out.

    python experiments/bench_instructions.py [--robot valkyrie_scale] [--pythonpath DIR]

``--pythonpath`` runs another checkout of the package (e.g. a worktree of an older commit)
for a before/after ratio in one run. The children run with ``python -P``: the package comes
from ``PYTHONPATH`` or the installation, never from the current folder.

Compiled kernels (numba): valgrind reports a reduced CPU, so numba would miss its cache and
compile inside the measured runs. Every run here uses its own cache folder and
``NUMBA_CPU_NAME=generic`` (no host-specific instructions: a slight pessimism), filled by one
warm-up run outside valgrind as long as the longest measured run (a shorter warm-up leaves
kernels that only later ticks call uncompiled: the short measured run then compiled them
under valgrind and the difference came out negative), so both measured runs load the same
machine code.

``--haswell`` pins ``NUMBA_CPU_FEATURES`` to an AVX2 + FMA set (valgrind runs AVX2, not
AVX-512) beside ``NUMBA_CPU_NAME=generic``: kernels that use fused multiply-adds (``_fma``)
then count the FMA instruction the host runs, not a call into libm's software ``fma``
(the plain ``generic`` target has no FMA), and vectorize as on the host.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

CHILD = """
import sys
from vhip_wbc.bench import bench_scenario
from vhip_wbc.trial import run_trial
r = run_trial(bench_scenario(sys.argv[1], float(sys.argv[2])))
print(r.ticks)
"""


HASWELL_FEATURES = ("+sse,+sse2,+sse3,+ssse3,+sse4.1,+sse4.2,+popcnt,+cx16,+avx,+avx2,+fma,+f16c,+bmi,+bmi2,+lzcnt,"
                    "+movbe")
FEATURES: str | None = None


def _env(pythonpath: str | None, cache_dir: str) -> dict[str, str]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, NUMBA_CPU_NAME="generic")
    if FEATURES:
        env["NUMBA_CPU_FEATURES"] = FEATURES
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    return env


def warm_up(robot: str, duration_s: float, pythonpath: str | None, cache_dir: str) -> None:
    """Outside valgrind: fill the numba cache with every kernel the measured runs call."""
    subprocess.run([sys.executable, "-P", "-c", CHILD, robot, str(duration_s)], capture_output=True, text=True,
                   env=_env(pythonpath, cache_dir), check=True)


def instructions(robot: str, duration_s: float, pythonpath: str | None, cache_dir: str) -> tuple[int, int]:
    env = _env(pythonpath, cache_dir)
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "cg.out")
        proc = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-P", "-c", CHILD,
             robot, str(duration_s)], capture_output=True, text=True, env=env, check=True)
        ticks = int(proc.stdout.strip().splitlines()[-1])
        m = re.search(r"Collected : (\d+)", proc.stderr)
        assert m, proc.stderr[-2000:]
        return int(m.group(1)), ticks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="valkyrie_scale")
    ap.add_argument("--pythonpath", action="append", default=[None],
                    help="another checkout to measure beside this one (repeatable)")
    ap.add_argument("--short", type=float, default=0.2)
    ap.add_argument("--long", type=float, default=0.6)
    ap.add_argument("--haswell", action="store_true", help="numba's target: generic + AVX2/FMA (see above)")
    args = ap.parse_args()
    global FEATURES
    FEATURES = HASWELL_FEATURES if args.haswell else None
    rows = []
    for pp in args.pythonpath:
        with tempfile.TemporaryDirectory() as cache:
            warm_up(args.robot, max(args.short, args.long), pp, cache)
            i0, n0 = instructions(args.robot, args.short, pp, cache)
            i1, n1 = instructions(args.robot, args.long, pp, cache)
        rows.append({"pythonpath": pp or "installed", "instructions_per_tick": (i1 - i0) / (n1 - n0),
                     "ticks": [n0, n1]})
    base = rows[0]["instructions_per_tick"]
    for r in rows:
        r["ratio_to_first"] = r["instructions_per_tick"] / base
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
