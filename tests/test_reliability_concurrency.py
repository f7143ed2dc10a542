"""Concurrency: one writer per output folder (a second search, resume or trial gets one
line and exit 2, writes nothing), unique temporary names, a duplicate-free store."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from search_helpers import GATED_TRIAL, search_argv, tree_snapshot, write_scenario

import tests.search_fakes as fakes
from vhip_wbc.cli import main
from vhip_wbc.outputs import LOCK_NAME, FolderLock, OutputBusyError, temp_path, write_atomic
from vhip_wbc.paths import REPO_ROOT, SCENARIOS_DIR
from vhip_wbc.search.store import TrialRecord, TrialStore, iter_lines, read_records

BUSY = "another vhip-wbc process is writing into this"


def test_second_lock_is_refused_and_released_on_exit(tmp_path):
    with FolderLock(tmp_path / "out"):
        with pytest.raises(OutputBusyError, match=BUSY):
            FolderLock(tmp_path / "out").acquire()
    with FolderLock(tmp_path / "out"):  # released: free again
        pass
    assert (tmp_path / "out" / LOCK_NAME).exists()


def test_lock_held_by_another_process(tmp_path):
    code = ("import sys, time; from vhip_wbc.outputs import FolderLock; "
            f"FolderLock({str(tmp_path)!r}).acquire(); print('locked', flush=True); "
            "time.sleep(30)")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(REPO_ROOT)})
    try:
        assert proc.stdout.readline().strip() == "locked"
        with pytest.raises(OutputBusyError):
            FolderLock(tmp_path).acquire()
    finally:
        proc.kill()  # a killed holder leaves no stale lock: the OS drops it
        proc.wait()
    FolderLock(tmp_path).acquire().release()


@pytest.mark.parametrize("resume", [False, True])
def test_second_search_into_a_busy_folder(tmp_path, capsys, resume):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "s"
    argv = search_argv(scen, out, "--directions", "0", "--workers", "1")
    if resume:
        assert main(argv) == 0
        argv.append("--resume")
    capsys.readouterr()
    with FolderLock(out):  # a search (or trial) running there
        before = tree_snapshot(out)
        assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and BUSY in err and str(out) in err
    assert tree_snapshot(out) == before


def test_two_concurrent_searches_one_wins(tmp_path):
    """Real processes racing for one folder: one finishes, the other exits 2; the store
    has no duplicate and no interleaved line. Load-independent: the first search's first
    trial waits at a gate (a file) until the second search has ended, so the first is
    known to be inside its locked region the whole time the second runs."""
    gate = tmp_path / "gate"
    gate.mkdir()
    scen = write_scenario(tmp_path, sleep_s=0)
    scen.write_text(scen.read_text() + f"  gate_dir: {str(gate)!r}\n")
    out = tmp_path / "s"
    argv = [sys.executable, "-m", "vhip_wbc",
            *search_argv(scen, out, "--directions", "0:360:90", "--workers", "1",
                         trial=GATED_TRIAL)]
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    first = subprocess.Popen(argv, cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120  # a safety net only; nothing races on it
        while not (gate / "started").exists():
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline, "the first search never started a trial"
            time.sleep(0.01)
        second = subprocess.run([*argv, "--resume"], cwd=REPO_ROOT, env=env,
                                capture_output=True, text=True, timeout=120)
        assert first.poll() is None  # held at the gate: it cannot have ended
    finally:
        (gate / "open").touch()
    _, first_err = first.communicate(timeout=300)
    assert first.returncode == 0, first_err
    assert second.returncode == 2 and BUSY in second.stderr, second.stderr
    assert second.stderr.count("\n") == 1 and str(out) in second.stderr
    records = read_records(out / "trials.jsonl")
    keys = [r.key for r in records]
    assert len(keys) == len(set(keys))
    # the winner's result is the fake's threshold (search_fakes.threshold), per direction
    results = json.loads((out / "results.json").read_text())["results"]
    assert len(results) == 8  # 4 directions x 2 controllers, each to the default resolution
    for r in results:
        thr = fakes.threshold(r["direction_deg"], r["controller"])
        assert r["max_normalized_impulse"] <= thr < r["min_failed_normalized_impulse"]


def test_trial_into_a_busy_folder(tmp_path, capsys):
    out = tmp_path / "runs"
    with FolderLock(out):
        assert main(["trial", str(SCENARIOS_DIR / "valkyrie_rear_default.yaml"),
                     "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and BUSY in err
    assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]


def test_temp_names_are_unique_and_cleaned(tmp_path):
    dest = tmp_path / "trial.mcap"
    with temp_path(dest) as a, temp_path(dest) as b:
        assert a != b and a.parent == b.parent == tmp_path
        a.write_bytes(b"a")
        b.write_bytes(b"b")
    assert dest.read_bytes() == b"a"  # the last rename wins; both were complete files
    with pytest.raises(RuntimeError), temp_path(dest) as c:
        c.write_bytes(b"half")
        raise RuntimeError
    assert dest.read_bytes() == b"a"
    write_atomic(tmp_path / "x.json", "{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.mcap", "x.json"]


def test_store_never_appends_a_key_twice(tmp_path):
    path = tmp_path / "trials.jsonl"
    rec = TrialRecord(0.0, "default", 0.25, True, {"recovered": True}, fingerprint="f")
    with TrialStore(path) as store:
        assert store.append(rec) is True
        assert store.append(rec) is False
    with TrialStore(path) as store:  # reopened: the keys on disk count too
        assert store.append(TrialRecord(0.0, "default", 0.25 + 1e-14, False, {}, "f")) is False
        assert store.append(TrialRecord(0.0, "default", 0.5, False, {}, "f")) is True
    assert len(list(iter_lines(Path(path)))) == 2
