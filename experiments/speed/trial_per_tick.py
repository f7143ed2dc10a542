"""Wall and CPU time per tick of whole unprofiled trials (``run_trial``, 4 s valkyrie_scale stand).

    PYTHONPATH=<checkout> python experiments/speed/trial_per_tick.py LABEL

One warm-up trial, then 5 trials in the same process: median (and min) wall time per tick
(the trial's own ``wall_s``) and median CPU time per tick. Interleave checkouts for a ratio.
"""

from __future__ import annotations

import statistics
import sys
import time

from vhip_wbc.bench import bench_scenario
from vhip_wbc.trial import run_trial


def main() -> None:
    label = sys.argv[1] if len(sys.argv) > 1 else "run"
    scenario = bench_scenario("valkyrie_scale", 4.0)
    run_trial(scenario)
    walls, cpus = [], []
    ticks = 1
    for _ in range(5):
        c0 = time.process_time()
        r = run_trial(scenario)
        cpus.append(time.process_time() - c0)
        walls.append(r.wall_s)
        ticks = r.ticks
    ms = 1e3 / ticks
    print(f"{label:6s} per tick: wall median {statistics.median(walls) * ms:.3f} ms (min {min(walls) * ms:.3f}), "
          f"CPU median {statistics.median(cpus) * ms:.3f} ms")


if __name__ == "__main__":
    main()
