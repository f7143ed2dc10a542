"""SIGKILL a running search, resume it: no finished trial re-runs, results as uninterrupted."""

import json
import os
import signal
import subprocess
import sys
import time

from search_helpers import SLOW_TRIAL, search_argv, write_scenario

from vhip_wbc.paths import REPO_ROOT
from vhip_wbc.search.store import read_records

ARGS = ("--directions", "0,180", "--resolution", "0.02", "--workers", "2", "--rechecks", "1")


def _cmd(argv):
    return [sys.executable, "-m", "vhip_wbc", *argv]


def _env():
    return {**os.environ, "PYTHONPATH": str(REPO_ROOT)}


def test_kill_and_resume(tmp_path):
    scen = write_scenario(tmp_path, sleep_s=0.15)
    out = tmp_path / "killed"
    argv = search_argv(scen, out, *ARGS, "--json", trial=SLOW_TRIAL)
    proc = subprocess.Popen(_cmd(argv), cwd=REPO_ROOT, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    log = out / "trials.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if log.exists() and log.read_bytes().count(b"\n") >= 5:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the search and its pool workers, no clean-up
    proc.wait()
    killed = read_records(log)
    assert 5 <= len(killed)
    assert not (out / "results.json").exists(), "killed before the end"

    resumed = subprocess.run(_cmd(argv + ["--resume"]), cwd=REPO_ROOT, env=_env(),
                             capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    doc = json.loads(resumed.stdout)
    final = read_records(log)
    keys = [r.key for r in final]
    assert len(keys) == len(set(keys)), "a finished trial ran twice"
    assert [r.key for r in final[: len(killed)]] == [r.key for r in killed]  # append-only
    assert doc["stats"]["trials_reused"] == len(killed)
    assert doc["stats"]["trials_run"] == len(final) - len(killed)

    plain = tmp_path / "plain"
    ref = subprocess.run(_cmd(search_argv(scen, plain, *ARGS, "--json", trial=SLOW_TRIAL)),
                         cwd=REPO_ROOT, env=_env(), capture_output=True, text=True, timeout=120)
    assert ref.returncode == 0, ref.stderr
    ref_doc = json.loads(ref.stdout)

    def comparable(d):
        return [{k: v for k, v in r.items() if k != "boundary_mcap"} for r in d["results"]]

    assert comparable(doc) == comparable(ref_doc)
    assert sum(r["trials"] for r in doc["results"]) == len(final)
    assert sorted(keys) == sorted(r.key for r in read_records(plain / "trials.jsonl"))
    # boundary logs were kept through the kill
    for r in doc["results"]:
        assert (out / r["boundary_mcap"]["recovered"]).is_file()
        assert (out / r["boundary_mcap"]["failed"]).is_file()
