"""``vhip-wbc regress``: pass, fail with a table (exit 1), improvements, --update, mismatch."""

import json

import pytest
from search_helpers import FAKE_LOADER, FAKE_TRIAL, search_argv, tree_snapshot, write_scenario

from vhip_wbc.cli import main

# the baseline names the fake trial function: the command line must say so too
REGRESS = ["--workers", "1", "--quiet", "--trial-fn", FAKE_TRIAL, "--scenario-loader", FAKE_LOADER]


@pytest.fixture()
def baseline(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    path = tmp_path / "base.json"
    argv = search_argv(scen, tmp_path / "s", "--directions", "0,180", "--resolution", "0.01",
                       "--rechecks", "0", "--workers", "1", "--save-baseline", str(path))
    assert main(argv) == 0
    capsys.readouterr()
    return path


def edit(path, fn):
    doc = json.loads(path.read_text())
    fn(doc)
    path.write_text(json.dumps(doc))


def test_unchanged_passes(baseline, capsys):
    assert main(["regress", str(baseline), *REGRESS]) == 0
    out = capsys.readouterr().out
    assert "0 regressed, 0 improved, 4 same (tolerance 0.01 m/s)" in out


def test_regression_fails_with_table(baseline, capsys):
    def raise_one(doc):  # pretend the baseline was better: now is a regression
        doc["results"][0]["max_normalized_impulse"] += 0.05
        doc["results"][1]["max_normalized_impulse"] -= 0.05
    edit(baseline, raise_one)
    assert main(["regress", str(baseline), *REGRESS]) == 1
    cap = capsys.readouterr()
    assert "1 regressed, 1 improved" in cap.out
    assert "REGRESSED" in cap.out and "improved" in cap.out
    assert "1 recoverable impulse(s) fell by more than 0.01 m/s: 0 deg default" in cap.err
    # a looser relative tolerance lets it pass
    assert main(["regress", str(baseline), *REGRESS,
                 "--tolerance", "25%"]) == 0


def test_update_rewrites(baseline, capsys):
    good = json.loads(baseline.read_text())
    edit(baseline, lambda d: d["results"][0].update(max_normalized_impulse=9.0))
    assert main(["regress", str(baseline), *REGRESS, "--update"]) == 0
    assert json.loads(baseline.read_text()) == good


def test_mismatched_scenario_exit_2(baseline, tmp_path, capsys):
    before = baseline.read_bytes()
    scen = tmp_path / "fake.yaml"
    scen.write_text(scen.read_text().replace("mass_kg: 127.3", "mass_kg: 90.0"))
    assert main(["regress", str(baseline), *REGRESS]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "scenario_digest: does not match the scenario" in err
    assert baseline.read_bytes() == before


@pytest.mark.parametrize("change,needle", [
    (lambda d: d.update(robot="atlas_scale"), "robot: does not match the scenario"),
    (lambda d: d.update(controllers=["default", "mpc"]), "unknown controller 'mpc'"),
    (lambda d: d["results"].pop(), "results do not cover"),
    (lambda d: d.update(scenario="scenarios/nope.yaml"), "does not exist"),
    (lambda d: d["bracket"].update(resolution=0), "resolution: must be > 0"),
    (lambda d: d.update(format="x"), "not a search baseline"),
])
def test_bad_baselines_exit_2(baseline, tmp_path, capsys, change, needle):
    edit(baseline, change)
    before = tree_snapshot(tmp_path)
    assert main(["regress", str(baseline), *REGRESS,
                 "--out", str(tmp_path / "rerun")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    assert tree_snapshot(tmp_path) == before
