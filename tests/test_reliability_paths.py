"""Paths: a search folder moved, copied or named relatively resumes with its own logs and
never touches a file outside it; every output path is checked before any work; a store is
only resumed by the search that made it; a finished search leaves no empty folders."""

from __future__ import annotations

import importlib
import json
import shutil
from pathlib import Path

import pytest
from search_helpers import FAKE_TRIAL, search_argv, tree_snapshot, write_scenario

from tests import search_fakes
from vhip_wbc.cli import main
from vhip_wbc.paths import SCENARIOS_DIR
from vhip_wbc.search.store import read_records

ARGS = ("--directions", "0,180", "--resolution", "0.02", "--rechecks", "1", "--workers", "1",
        "--json")
INTERRUPTING = "tests.test_reliability_paths:interrupting_trial"
_calls = {"n": 0, "limit": 10**9}


def interrupting_trial(mapping: dict, **kwargs) -> dict:
    """The fake trial, but Ctrl-C arrives during call number ``limit`` (in process)."""
    _calls["n"] += 1
    if _calls["n"] >= _calls["limit"]:
        raise KeyboardInterrupt
    return search_fakes.trial(mapping, **kwargs)


def run_json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def comparable(doc: dict) -> list[dict]:
    return doc["results"]  # boundary_mcap paths included: they are relative to --out


@pytest.fixture()
def interrupted(tmp_path, capsys):
    """A search stopped after 7 trials, its logs still in trials/ (as after a kill)."""
    scen = write_scenario(tmp_path, sleep_s=0)
    ref = run_json(capsys, search_argv(scen, tmp_path / "ref", *ARGS))
    # the counter of the module the executor imports (pytest imports this file apart)
    calls = importlib.import_module(INTERRUPTING.partition(":")[0])._calls
    calls.update(n=0, limit=8)
    out = tmp_path / "orig"
    try:
        assert main(search_argv(scen, out, *ARGS, trial=INTERRUPTING)) == 130
    finally:
        calls.update(n=0, limit=10**9)
    capsys.readouterr()
    assert len(read_records(out / "trials.jsonl")) == 7
    assert list((out / "trials").rglob("*.mcap")), "logs of unfinished pairs are kept"
    return scen, out, ref


def test_store_paths_are_relative(interrupted):
    _, out, _ = interrupted
    kept = 0
    for rec in read_records(out / "trials.jsonl"):
        mcap = rec.result["mcap"]
        assert mcap and not Path(mcap).is_absolute() and ".." not in Path(mcap).parts
        kept += (out / mcap).is_file()  # logs off the bracket were deleted, as designed
    assert kept == len(list((out / "trials").rglob("*.mcap"))) > 0


def test_resume_a_copy_by_relative_name_leaves_the_original_alone(interrupted, tmp_path,
                                                                  capsys, monkeypatch):
    scen, out, ref = interrupted
    shutil.copytree(out, tmp_path / "copy")
    original = tree_snapshot(out)
    monkeypatch.chdir(tmp_path)
    doc = run_json(capsys, search_argv(scen, Path("copy"), *ARGS, "--resume",
                                       trial=INTERRUPTING))
    assert tree_snapshot(out) == original, "resuming the copy changed the original"
    assert comparable(doc) == comparable(ref)
    assert doc["stats"]["trials_reused"] == 7
    for r in doc["results"]:
        for role in ("recovered", "failed"):
            assert (tmp_path / "copy" / r["boundary_mcap"][role]).is_file()


def test_resume_a_moved_folder_finds_its_logs(interrupted, tmp_path, capsys):
    scen, out, ref = interrupted
    moved = tmp_path / "elsewhere" / "moved"
    moved.parent.mkdir()
    out.rename(moved)
    doc = run_json(capsys, search_argv(scen, moved, *ARGS, "--resume", trial=INTERRUPTING))
    assert comparable(doc) == comparable(ref)
    for r in doc["results"]:
        for role in ("recovered", "failed"):
            assert (moved / r["boundary_mcap"][role]).is_file()
    assert not (moved / "trials").exists(), "no empty trials/ folders after a finished search"


def test_paths_outside_the_folder_are_never_touched(interrupted, tmp_path, capsys):
    """An older store named logs by absolute path: a copy of it must not delete them."""
    scen, out, _ = interrupted
    outside = tmp_path / "outside.mcap"
    outside.write_bytes(b"someone else's log")
    lines = (out / "trials.jsonl").read_text().splitlines()
    for k, line in enumerate(lines):
        obj = json.loads(line)
        obj["result"]["mcap"] = str(outside) if k % 2 else "../outside.mcap"
        lines[k] = json.dumps(obj)
    (out / "trials.jsonl").write_text("\n".join(lines) + "\n")
    run_json(capsys, search_argv(scen, out, *ARGS, "--resume", trial=INTERRUPTING))
    assert outside.read_bytes() == b"someone else's log"


def test_finished_search_leaves_no_empty_folders(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "s"
    run_json(capsys, search_argv(scen, out, *ARGS))
    assert not (out / "trials").exists()
    empty = [p for p in out.rglob("*") if p.is_dir() and not any(p.iterdir())]
    assert empty == []


# ----------------------------------------------------------------- the identity of a store


def test_resume_without_search_json_refuses_another_scenario(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "s"
    run_json(capsys, search_argv(scen, out, *ARGS))
    (out / "search.json").unlink()
    (out / "results.json").unlink()
    before = tree_snapshot(out)
    scen.write_text(scen.read_text().replace("mass_kg: 127.3", "mass_kg: 90.0"))
    assert main(search_argv(scen, out, *ARGS, "--resume")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "trials.jsonl: cannot resume: record 1 was recorded for another scenario" in err
    assert tree_snapshot(out) == before
    # the same scenario may resume it (the records vouch for themselves)
    scen.write_text(scen.read_text().replace("mass_kg: 90.0", "mass_kg: 127.3"))
    doc = run_json(capsys, search_argv(scen, out, *ARGS, "--resume"))
    assert doc["stats"]["trials_run"] == 0


def test_records_without_fingerprint_need_search_json(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "s"
    run_json(capsys, search_argv(scen, out, *ARGS))
    log = out / "trials.jsonl"
    legacy = [json.loads(line) for line in log.read_text().splitlines()]
    for obj in legacy:
        del obj["fingerprint"]
    log.write_text("".join(json.dumps(o) + "\n" for o in legacy))
    doc = run_json(capsys, search_argv(scen, out, *ARGS, "--resume"))  # search.json vouches
    assert doc["stats"]["trials_run"] == 0
    (out / "search.json").unlink()
    assert main(search_argv(scen, out, *ARGS, "--resume")) == 2
    assert "has no scenario fingerprint and there is no search.json" in capsys.readouterr().err


# ------------------------------------------------------------- output paths checked first

UNWRITABLE = "/proc/vhip_wbc_no_such_dir/out"  # /proc refuses new entries, even to root


@pytest.mark.parametrize("kind", ["file", "unwritable"])
def test_trial_out_checked_before_the_trial(tmp_path, capsys, kind):
    target = tmp_path / "a_file"
    target.write_text("keep")
    out = str(target) if kind == "file" else UNWRITABLE
    scenario = str(SCENARIOS_DIR / "valkyrie_rear_default.yaml")
    assert main(["trial", scenario, "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and out in err
    assert ("must be a folder; this is an existing file" if kind == "file"
            else "cannot be created") in err
    assert target.read_text() == "keep"


@pytest.mark.parametrize("kind", ["file", "unwritable"])
def test_search_out_checked_before_the_search(tmp_path, capsys, kind):
    scen = write_scenario(tmp_path, sleep_s=0)
    target = tmp_path / "a_file"
    target.write_text("keep")
    out = target if kind == "file" else Path(UNWRITABLE)
    before = tree_snapshot(tmp_path)
    assert main(search_argv(scen, out, "--directions", "0", "--workers", "1",
                            trial=FAKE_TRIAL)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(out) in err
    assert tree_snapshot(tmp_path) == before


def test_search_save_baseline_checked_before_the_search(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    (tmp_path / "adir").mkdir()
    assert main(search_argv(scen, tmp_path / "s", "--save-baseline",
                            str(tmp_path / "adir"))) == 2
    assert "--save-baseline must be a file; this is a folder" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("kind", ["file", "unwritable"])
def test_plot_out_checked_before_plotting(tmp_path, capsys, kind):
    target = tmp_path / "a_file"
    target.write_text("keep")
    out = str(target) if kind == "file" else UNWRITABLE
    assert main(["plot", "--results", str(tmp_path / "results.json"), "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and out in err
    assert target.read_text() == "keep"
