"""Plain trials at the impulses where the committed polar and a warm-started polar disagree.

    python experiments/speed/nonmonotone_points.py

Each trial is exactly the search's (``trial_mapping`` of the committed polar's scenario,
direction, controller and impulse), run from t = 0 in this process; one JSON line each:
direction, controller, impulse, recovered, criterion, cause, simulated seconds.
"""

from __future__ import annotations

import json

from vhip_wbc.search.spec import trial_mapping
from vhip_wbc.trial import load_scenario_mapping, run_scenario_mapping

POINTS = [
    (70.0, "default", [0.515625, 0.525, 0.567187, 0.571875]),
    (135.0, "vertical_motion", [0.389062, 0.45, 0.492188, 0.496875]),
    (120.0, "vertical_motion", [0.492188, 0.496875, 0.50625, 0.510938]),
]


def main() -> None:
    base = load_scenario_mapping("scenarios/valkyrie_rear_default.yaml")
    for direction, controller, impulses in POINTS:
        for i in impulses:
            r = run_scenario_mapping(trial_mapping(base, direction, controller, i))
            print(json.dumps([direction, controller, i, r["recovered"], r["reason"], r["cause"],
                              round(r["sim_s"], 3)]), flush=True)


if __name__ == "__main__":
    main()
