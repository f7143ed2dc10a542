"""Trials forked from a shared unpushed prefix (vhip_wbc.shared_prefix) give the plain
trial's result and log bit for bit.

Oracle: the plain trial run from t = 0 in this process (``run_scenario_mapping``), whose
every result field (wall time aside) and every logged array must be *identical* doubles —
not close. Cases cover a recovered (early-stopped) push, a fall, the vertical-motion
controller, sensor noise and torque lag (seeded random streams that run through the
prefix), and two pushes whose directions differ sharing one parked process.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from result_compare import same  # next to this file

from vhip_wbc import shared_prefix
from vhip_wbc.recording.trial_log import read_trial_recording
from vhip_wbc.trial import run_scenario_mapping

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")

BASE = {"robot": "valkyrie_scale", "controller": {"type": "default"}, "duration_s": 2.2,
        "push": {"direction_deg": 0.0, "normalized_impulse": 0.2, "duration_s": 0.15, "start_s": 0.4}}
NOISY = {"seed": 3, "sensing": {"joint_velocity_noise_radps": 0.02, "latency_ticks": 1},
         "actuation": {"bandwidth_hz": 40.0}}


def mapping(direction: float, impulse: float, controller: str = "default", hardware: dict | None = None) -> dict:
    m = {**BASE, "controller": {"type": controller},
         "push": {**BASE["push"], "direction_deg": direction, "normalized_impulse": impulse}}
    if hardware is not None:
        m["hardware"] = hardware
    return m


def strip(result: dict) -> dict:
    return {k: v for k, v in result.items() if k not in ("wall_s", "mcap")}


CASES = [
    ("recovered", mapping(0.0, 0.2)),
    ("fall", mapping(30.0, 0.8)),
    ("vertical_motion", mapping(180.0, 0.3, "vertical_motion")),
    ("noisy_hardware", mapping(90.0, 0.3, hardware=NOISY)),
]


@pytest.mark.parametrize("name,m", CASES, ids=[c[0] for c in CASES])
def test_forked_trial_equals_plain_trial(tmp_path, name, m):
    plain = run_scenario_mapping(m, out_dir=tmp_path / "plain", log=True)
    shared_prefix.release_all()
    forked = shared_prefix.run_mapping(m, out_dir=tmp_path / "forked", log=True)
    forked_again = shared_prefix.run_mapping(m, out_dir=tmp_path / "again", log=True)
    stats = shared_prefix.stats()
    shared_prefix.release_all()
    assert stats["shared"] >= 2, "the trials did not run from the shared prefix"
    assert same(strip(plain), strip(forked)), {k: (plain[k], forked[k]) for k in plain
                                               if k not in ("wall_s", "mcap") and not same(plain[k], forked[k])}
    assert same(strip(forked), strip(forked_again))
    if name == "fall":
        assert not plain["recovered"]
    a, b = read_trial_recording(plain["mcap"]), read_trial_recording(forked["mcap"])
    assert np.array_equal(a.time_s, b.time_s)
    assert a.channels.keys() == b.channels.keys()
    for topic, fields in a.channels.items():
        for f, arr in fields.items():
            if (topic, f) == ("/qp", "solve_time"):  # wall clock: differs between any two runs
                continue
            assert np.array_equal(arr, b.channels[topic][f], equal_nan=arr.dtype.kind == "f"), (topic, f)


def test_directions_and_sizes_share_one_parked_process(tmp_path):
    """Pushes of other directions and sizes reuse the prefix (one parked process) and still
    match their plain trials; another controller is another prefix."""
    shared_prefix.release_all()
    before = shared_prefix.stats()
    runs = [mapping(0.0, 0.25), mapping(120.0, 0.35), mapping(240.0, 0.15), mapping(0.0, 0.25, "vertical_motion")]
    forked = [shared_prefix.run_mapping(m) for m in runs]
    after = shared_prefix.stats()
    shared_prefix.release_all()
    assert after["parked"] - before["parked"] == 2
    assert after["shared"] - before["shared"] == 4
    for m, f in zip(runs, forked, strict=True):
        assert same(strip(run_scenario_mapping(m)), strip(f))
    assert forked[1]["direction_deg"] == 120.0
    assert math.isclose(forked[2]["normalized_impulse"], 0.15, rel_tol=1e-12)


def test_what_cannot_share_runs_plainly():
    """A ball acts from t = 0 (no key); a trial that ends before its push is detected by the
    parked process, and its prefix then runs plainly, with the plain result."""
    assert shared_prefix.prefix_key({**BASE, "push": {"kind": "ball", "direction_deg": 0}}) is None
    assert shared_prefix.prefix_key(mapping(0, 0.2)) == shared_prefix.prefix_key(mapping(90, 0.4))
    later = {**mapping(0, 0.2), "push": {**mapping(0, 0.2)["push"], "start_s": 0.5}}
    assert shared_prefix.prefix_key(mapping(0, 0.2)) != shared_prefix.prefix_key(later)
    # thrown forward at 1.5 m/s, the robot falls before its push at 2.0 s
    early = {**mapping(0.0, 0.2), "duration_s": 2.2, "initial": {"com_velocity_mps": [1.5, 0.0]},
             "push": {**BASE["push"], "start_s": 2.0}}
    before = shared_prefix.stats()
    result = shared_prefix.run_mapping(early)
    again = shared_prefix.run_mapping(early)
    after = shared_prefix.stats()
    shared_prefix.release_all()
    assert after["plain"] - before["plain"] == 2 and after["shared"] == before["shared"]
    assert same(strip(result), strip(run_scenario_mapping(early))) and same(strip(result), strip(again))


def test_pushed_walking_trial_from_a_shared_prefix():
    """Walking: the push's step and the steps still needed are read again after the pause
    (the parked trial had another push); the forked trial equals the plain one. Also the
    default suite's pushed-walk recovery verdict: a push in single support 0 of a 5-step
    walk is recovered after the four further steps the thesis asks (6-3-1)."""
    from vhip_wbc.search.spec import trial_mapping
    from vhip_wbc.trial import load_scenario_mapping

    base = load_scenario_mapping("scenarios/walking_push_search.yaml",
                                 ["walking.steps=5", "push.step=0"])  # the shortest pushed walk
    first, m = trial_mapping(base, 90.0, "default", 0.05), trial_mapping(base, 0.0, "default", 0.1)
    shared_prefix.release_all()
    shared_prefix.run_mapping(first)  # parks the prefix with the 90-degree push
    forked = shared_prefix.run_mapping(m)
    stats = shared_prefix.stats()
    shared_prefix.release_all()
    plain = run_scenario_mapping(m)
    assert stats["shared"] >= 2
    # the pushed walk's verdict: recovered = the four steps after the pushed one completed
    # (0.1 m/s from behind; 0.6 m/s falls, tests/test_fast_counterparts.py's walking fall)
    assert plain["recovered"] and plain["reason"] == "recovered" and plain["steps_completed"] == 5
    assert plain["direction_deg"] == 0.0
    assert same(strip(plain), strip(forked))
