"""Re-run, on this checkout, the trials of a walking polar that ended as controller_failure.

    python experiments/walking/recheck_failures.py experiments/walking/polar5_d0.2

The 5-degree polars ran before the fix of the NaN during falls (an unreachable touchdown
gave the height law −inf); that fix changes only trials that ended as controller_failure.
Printed per such trial: direction, controller, impulse, recovered now, reason now. If none
recovers, every answer of the polar stands.
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor

from vhip_wbc.trial import load_scenario_mapping, run_scenario_mapping


def run(args: tuple) -> tuple:
    folder, d, c, i = args
    search = json.load(open(f"{folder}/search.json"))
    over = [*search.get("overrides", []), f"push.direction_deg={d}", f"push.normalized_impulse={i}",
            f"controller.type={c}"]
    m = load_scenario_mapping(search["scenario"], over)  # relative to the repository root
    r = run_scenario_mapping(m, source="recheck")
    return d, c, i, r["recovered"], r["reason"]


def main() -> int:
    folder = sys.argv[1]
    todo = []
    for line in open(f"{folder}/trials.jsonl"):
        x = json.loads(line)
        r = x.get("result", x)
        if r.get("reason") == "controller_failure":
            todo.append((folder, r["direction_deg"], r["controller"], r["normalized_impulse"]))
    with ProcessPoolExecutor(2) as ex:
        for out in ex.map(run, todo):
            print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
