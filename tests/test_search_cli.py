"""The search command end to end with the synthetic trial function (tests/search_fakes.py)."""

import json
from pathlib import Path

import pytest
from search_helpers import (
    FAKE_TRIAL,
    search_argv,
    tree_snapshot,
    write_scenario,
)

import tests.search_fakes as fakes
from vhip_wbc.cli import main
from vhip_wbc.search.store import read_records

DIRS = "0,90,180,270"


def run_json(capsys, argv):
    code = main(argv + ["--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def strip(records):
    return [{k: v for k, v in r.items() if k != "boundary_mcap"} for r in records]


def test_search_outputs_and_json(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "out"
    doc = run_json(capsys, search_argv(scen, out, "--directions", DIRS, "--resolution", "0.005",
                                       "--workers", "1"))
    res = doc["results"]
    assert len(res) == 8
    for r in res:
        for key in ("direction_deg", "controller", "max_normalized_impulse", "max_impulse_ns",
                    "trials"):
            assert key in r
        thr = fakes.threshold(r["direction_deg"], r["controller"])
        assert thr - 0.005 <= r["max_normalized_impulse"] <= thr
        assert r["max_impulse_ns"] == pytest.approx(127.3 * r["max_normalized_impulse"])
        assert r["status"] == "converged" and not r["non_monotone"]
        # the largest recovered trial's controller summary rides along (polar actions)
        assert r["boundary_controller_summary"] == {"impulse_seen": r["max_normalized_impulse"]}
    for name in ("trials.jsonl", "search.json", "results.json", "results.csv", "gains.csv",
                 "gains.md", "polar.png"):
        assert (out / name).is_file(), name
    assert (out / "polar.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    total = sum(r["trials"] for r in res)
    assert len(read_records(out / "trials.jsonl")) == total == doc["stats"]["trials_run"]
    # gains: the fake follows the thesis pattern, measured within the resolution
    s = doc["summary"]
    assert s["rear"]["change_pct"] == pytest.approx(9.0, abs=3.0)
    assert s["front"]["change_pct"] == pytest.approx(-7.0, abs=3.0)
    assert s["side"]["directions_deg"] == [90.0, 270.0]
    assert s["side"]["change_pct"] == pytest.approx(4.0, abs=3.0)
    md = (out / "gains.md").read_text()
    assert "| rear | 0 |" in md and "+9 |" in md
    assert (out / "results.csv").read_text().count("\n") == 9


def test_boundary_logs_kept_and_others_deleted(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "out"
    doc = run_json(capsys, search_argv(scen, out, "--directions", "0,90", "--controllers",
                                       "default", "--resolution", "0.01", "--workers", "1"))
    for r in doc["results"]:
        b = r["boundary_mcap"]
        rec = out / b["recovered"]
        fail = out / b["failed"]
        assert rec.is_file() and fail.is_file()
        assert repr(r["max_normalized_impulse"]).encode() in rec.read_bytes()
        assert repr(r["min_failed_normalized_impulse"]).encode() in fail.read_bytes()
    mcaps = sorted(p.relative_to(out) for p in out.rglob("*.mcap"))
    assert len(mcaps) == 4  # two per pair, every other trial's log deleted
    assert not (out / "trials").exists() or not any((out / "trials").rglob("*.mcap"))


def test_workers_1_and_2_identical(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    a = run_json(capsys, search_argv(scen, tmp_path / "a", "--directions", "0:360:60",
                                     "--workers", "1", "--no-boundary-logs"))
    b = run_json(capsys, search_argv(scen, tmp_path / "b", "--directions", "0:360:60",
                                     "--workers", "2", "--no-boundary-logs"))
    assert strip(a["results"]) == strip(b["results"])
    assert a["gains"] == b["gains"]


def test_non_monotone_reported(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0, non_monotone=True)
    doc = run_json(capsys, search_argv(scen, tmp_path / "o", "--directions", "0",
                                       "--resolution", "0.01", "--workers", "1"))
    by_c = {r["controller"]: r for r in doc["results"]}
    assert by_c["default"]["non_monotone"] is True
    assert by_c["default"]["inversions"]
    assert by_c["vertical_motion"]["non_monotone"] is False
    assert (tmp_path / "o" / by_c["default"]["boundary_mcap"]["inversions"][0]).is_file()


def test_non_monotone_warning_on_stderr(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0, non_monotone=True)
    assert main(search_argv(scen, tmp_path / "o", "--directions", "0", "--controllers",
                            "default", "--workers", "1")) == 0
    cap = capsys.readouterr()
    assert "warning: non-monotone outcome at 0 deg, default: fell at" in cap.err
    assert "NON-MONOTONE" in cap.out


def test_resume_in_process_reruns_nothing(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "out"
    argv = search_argv(scen, out, "--directions", DIRS, "--workers", "1")
    first = run_json(capsys, argv)
    again = run_json(capsys, argv + ["--resume"])
    assert again["stats"]["trials_run"] == 0
    assert again["stats"]["trials_reused"] == first["stats"]["trials_run"]
    assert again["results"] == first["results"]


@pytest.mark.parametrize("extra,needle", [
    (["--directions", "north"], "--directions: expected a number of degrees, got 'north'"),
    (["--controllers", "default,mpc"], "--controllers: unknown controller 'mpc'"),
    (["--resolution", "0"], "resolution: must be > 0 m/s"),
    (["--resolution", "-0.01"], "resolution: must be > 0 m/s"),
    (["--workers", "0"], "--workers: must be an integer >= 1"),
    (["--trial-fn", "nosuch.module:fn"], "--trial-fn: cannot import 'nosuch.module'"),
    (["--set", "controller.type=mpc"], "controller.type: unknown controller"),
    (["--ray-address", "auto"], "--ray-address: only meaningful with --executor ray"),
])
def test_bad_input_one_line_exit_2_out_untouched(tmp_path, capsys, extra, needle):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "out"
    # a finished search in --out, which a bad invocation must not damage
    assert main(search_argv(scen, out, "--directions", "0", "--workers", "1")) == 0
    before = tree_snapshot(out)
    capsys.readouterr()
    code = main(search_argv(scen, out, "--resume", *extra))
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("vhip-wbc search: error: "), err
    assert needle in err
    assert tree_snapshot(out) == before


def test_existing_out_needs_resume_and_same_search(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "out"
    assert main(search_argv(scen, out, "--directions", "0", "--workers", "1")) == 0
    before = tree_snapshot(out)
    capsys.readouterr()
    assert main(search_argv(scen, out, "--directions", "0", "--workers", "1")) == 2
    assert "already holds a search; pass --resume" in capsys.readouterr().err
    assert main(search_argv(scen, out, "--directions", "90", "--resume")) == 2
    assert "differs from the one recorded there in directions_deg" in capsys.readouterr().err
    assert tree_snapshot(out) == before


def test_bad_input_never_creates_out(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "fresh"
    assert main(search_argv(scen, out, "--directions", "0:360:0")) == 2
    assert main(search_argv(tmp_path / "missing.yaml", out)) == 2
    assert not out.exists()
    assert "no such scenario file" in capsys.readouterr().err


def test_help_teaches(capsys):
    with pytest.raises(SystemExit):
        main(["search", "--help"])
    text = capsys.readouterr().out
    for needle in ("m/s", "0:360:5", "--resume", "bisection", "examples:", "0 = from behind"):
        assert needle in text
    assert FAKE_TRIAL not in text


def test_resume_refuses_an_edited_robot(tmp_path, capsys):
    """A resumed search must not reuse trials simulated with other robot files."""
    import shutil

    from vhip_wbc.paths import ROBOTS_DIR

    robot = tmp_path / "robot"
    shutil.copytree(Path(ROBOTS_DIR) / "valkyrie_scale", robot)
    scen = write_scenario(tmp_path, sleep_s=0)
    scen.write_text(scen.read_text().replace("robot: fake_biped", f"robot: {robot / 'valkyrie_scale.yaml'}"))
    out = tmp_path / "out"
    assert main(search_argv(scen, out, "--directions", "0", "--workers", "1")) == 0
    assert json.loads((out / "search.json").read_text())["robot_digest"]
    assert main(search_argv(scen, out, "--directions", "0", "--resume")) == 0  # same files
    before = tree_snapshot(out)
    capsys.readouterr()
    mjcf = robot / "valkyrie_scale.xml"
    mjcf.write_text(mjcf.read_text().replace('<option ', '<option impratio="1" ', 1))
    assert main(search_argv(scen, out, "--directions", "0", "--resume")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "robot_digest (the robot's description YAML or its MJCF changed)" in err
    assert tree_snapshot(out) == before
