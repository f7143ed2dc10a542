"""Baselines store their scenario relative to the baseline file (search --save-baseline and
regress --update), so a baseline folder moves with its scenario; regress --json."""

from __future__ import annotations

import json
import shutil

from search_helpers import FAKE_LOADER, FAKE_TRIAL, search_argv, write_scenario

from vhip_wbc.cli import main

REGRESS = ["--workers", "1", "--quiet", "--trial-fn", FAKE_TRIAL, "--scenario-loader", FAKE_LOADER]


def _make(tmp_path, capsys):
    (tmp_path / "proj" / "scen").mkdir(parents=True)
    (tmp_path / "proj" / "ci").mkdir()
    scen = write_scenario(tmp_path / "proj" / "scen", sleep_s=0)
    path = tmp_path / "proj" / "ci" / "base.json"
    argv = search_argv(scen, tmp_path / "s", "--directions", "0,180", "--resolution", "0.01",
                       "--rechecks", "0", "--workers", "1", "--save-baseline", str(path))
    assert main(argv) == 0
    capsys.readouterr()
    return path


def test_saved_and_updated_baselines_are_relative_and_movable(tmp_path, capsys, monkeypatch):
    path = _make(tmp_path, capsys)
    assert json.loads(path.read_text())["scenario"] == "../scen/fake.yaml"
    moved = tmp_path / "elsewhere"
    shutil.move(tmp_path / "proj", moved)
    monkeypatch.chdir(tmp_path)  # neither the baseline's nor the scenario's folder
    base = moved / "ci" / "base.json"
    assert main(["regress", str(base), *REGRESS, "--update"]) == 0
    assert json.loads(base.read_text())["scenario"] == "../scen/fake.yaml"
    capsys.readouterr()
    assert main(["regress", str(base), *REGRESS, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["same"] == 4 and doc["regressed"] == 0 and not doc["updated"]
    assert {r["verdict"] for r in doc["rows"]} == {"same"}
    assert doc["tolerance"] == {"value": 0.01, "relative": False}


def test_regress_json_on_a_regression_exits_1(tmp_path, capsys):
    path = _make(tmp_path, capsys)
    doc = json.loads(path.read_text())
    doc["results"][0]["max_normalized_impulse"] += 0.05
    path.write_text(json.dumps(doc))
    assert main(["regress", str(path), *REGRESS, "--json"]) == 1
    cap = capsys.readouterr()
    assert json.loads(cap.out)["regressed"] == 1
