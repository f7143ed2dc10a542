"""Wall time per tick of the search's kind of trial: pushed, from t = 0, in this process.

    PYTHONPATH=<checkout> python -P experiments/speed/push_trials.py LABEL [--rounds 3]

`vhip-wbc bench` times an unpushed stand; a search's trials are pushes, whose ticks cost
more (the QP takes more iterations while the push acts and the robot recovers) and which
run code a stand never reaches (the push's per-physics-step calls). Here: the trials of the
search scenario (scenarios/valkyrie_rear_default.yaml of the checkout imported) at 8
directions × 3 sizes (0.15, 0.3, 0.45 m/s normalized) × both thesis controllers, one
warm-up set, then ``--rounds`` sets; per round the sum of the trials' ``wall_s`` over the
sum of their ticks (and the process's CPU time per tick, trial set-up included). Prints the
median of the rounds and their range; interleave checkouts
for a ratio (run it with ``-P`` so that the checkout comes from ``PYTHONPATH``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import vhip_wbc
from vhip_wbc.search.spec import trial_mapping
from vhip_wbc.trial import load_scenario_mapping, run_scenario_mapping

DIRECTIONS_DEG = (0, 45, 90, 135, 180, 225, 270, 315)
IMPULSES = (0.15, 0.3, 0.45)
CONTROLLERS = ("default", "vertical_motion")


def one_round(base: dict) -> tuple[float, int]:
    wall, ticks = 0.0, 0
    for controller in CONTROLLERS:
        for d in DIRECTIONS_DEG:
            for i in IMPULSES:
                r = run_scenario_mapping(trial_mapping(base, d, controller, i))
                wall += r["wall_s"]
                ticks += r["ticks"]
    return wall, ticks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("label", nargs="?", default="run")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    root = Path(vhip_wbc.__file__).resolve().parents[1]
    base = load_scenario_mapping(root / "scenarios" / "valkyrie_rear_default.yaml")
    one_round(base)  # warm-up: kernels loaded, caches filled
    per_tick, cpu_per_tick = [], []
    ticks = 0
    for _ in range(a.rounds):
        c0 = time.process_time()
        wall, ticks = one_round(base)
        per_tick.append(wall / ticks * 1e3)
        cpu_per_tick.append((time.process_time() - c0) / ticks * 1e3)
    print(f"{a.label:8s} {len(CONTROLLERS) * len(DIRECTIONS_DEG) * len(IMPULSES)} trials, {ticks} ticks per round: "
          f"wall per tick median {statistics.median(per_tick):.4f} ms "
          f"(range {min(per_tick):.4f}-{max(per_tick):.4f}, {a.rounds} rounds), "
          f"CPU per tick median {statistics.median(cpu_per_tick):.4f} ms [{root}]")


if __name__ == "__main__":
    main()
