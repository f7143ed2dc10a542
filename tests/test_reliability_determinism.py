"""Determinism: a trial's result (every field except ``wall_s``) is the same bit for bit in
any process, and a search's results.json is the same for --workers 1 and 2 (except
``stats.wall_s``). Mechanism and fix: :mod:`vhip_wbc.qp_backend`."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from vhip_wbc.cli import main
from vhip_wbc.paths import REPO_ROOT, SCENARIOS_DIR
from vhip_wbc.search.store import read_records

# A fresh process whose C heap is laid out differently (n mallocs of k bytes first):
# with proxsuite's AVX builds these layouts gave two different trial results.
TRIAL = """
import ctypes, json, sys
libc = ctypes.CDLL(None)
libc.malloc.restype = ctypes.c_void_p
keep = [libc.malloc(int(sys.argv[1])) for _ in range(int(sys.argv[2]))]
from vhip_wbc.qp_backend import backend
from vhip_wbc.scenario import load_scenario
from vhip_wbc.trial import run_trial
s = load_scenario(sys.argv[3], ["duration_s=1.6", "push.start_s=0.3", "sim.early_stop=false"])
r = run_trial(s).to_dict()
r.pop("wall_s")
print(json.dumps({"backend": backend(), "result": r}))
"""

SCENARIO = SCENARIOS_DIR / "valkyrie_rear_vertical.yaml"


def _env() -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    env.pop("VHIP_WBC_QP_SIMD", None)
    return env


def _trial_in_fresh_process(size: int, count: int) -> dict:
    out = subprocess.run([sys.executable, "-c", TRIAL, str(size), str(count), str(SCENARIO)],
                         cwd=REPO_ROOT, env=_env(), capture_output=True, text=True,
                         timeout=300, check=True)
    return json.loads(out.stdout)


def test_trial_bit_identical_across_processes_and_heap_layouts():
    runs = [_trial_in_fresh_process(size, count) for size, count in ((1000, 7), (8, 1), (40, 7))]
    assert {r["backend"] for r in runs} == {"proxsuite.proxsuite_pywrap"}
    first = runs[0]["result"]
    assert first["ticks"] == 800 and first["energy_j"] > 0
    for other in runs[1:]:
        # json round trip of floats is exact: equal dicts = equal bits in every field
        assert other["result"] == first


def test_search_results_identical_for_1_and_2_workers(tmp_path, capsys):
    docs, trials = [], []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        argv = ["search", str(SCENARIO), "--set", "duration_s=2.0", "--set", "push.start_s=0.3",
                "--directions", "0", "--controllers", "default,vertical_motion",
                "--max-impulse", "0.4", "--impulse-cap", "0.4", "--resolution", "0.1",
                "--rechecks", "0", "--no-boundary-logs", "--quiet", "--workers", workers,
                "--out", str(out)]
        assert main(argv) == 0
        capsys.readouterr()
        doc = json.loads((out / "results.json").read_text())
        del doc["stats"]["wall_s"]
        docs.append(doc)
        trials.append(sorted(
            (r.key, {k: v for k, v in r.result.items() if k != "wall_s"})
            for r in read_records(out / "trials.jsonl")))
    assert docs[0] == docs[1]
    assert trials[0] == trials[1]  # every stored float of every trial, bit for bit
    assert any(r["boundary_energy_j"] for r in docs[0]["results"])
