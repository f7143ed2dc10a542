"""A local Ray gives the same results as the local pool (slow: ray.init costs seconds)."""

import json
import os
import subprocess
import sys

import pytest
from search_helpers import search_argv, write_scenario

from vhip_wbc.paths import REPO_ROOT

pytest.importorskip("ray")


@pytest.mark.slow
def test_ray_matches_local(tmp_path):
    scen = write_scenario(tmp_path, sleep_s=0)
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT), "RAY_AUTH_MODE": "disabled",
           "RAY_USAGE_STATS_ENABLED": "0"}
    docs = {}
    for kind in ("ray", "local"):
        argv = search_argv(scen, tmp_path / kind, "--directions", "0,90,180",
                           "--executor", kind, "--workers", "2", "--no-boundary-logs", "--json")
        proc = subprocess.run([sys.executable, "-m", "vhip_wbc", *argv], cwd=REPO_ROOT, env=env,
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        docs[kind] = json.loads(proc.stdout)
    assert docs["ray"]["results"] == docs["local"]["results"]
    assert docs["ray"]["stats"]["trials_run"] == sum(r["trials"] for r in docs["ray"]["results"])
