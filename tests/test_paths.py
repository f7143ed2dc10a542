"""Built-in names and user paths resolve from any working directory; the missing
`robots` extra is named in one line; baselines store scenario paths relative to themselves."""

from __future__ import annotations

import importlib.metadata
import json

import pytest

from vhip_wbc import paths
from vhip_wbc.cli import main


def test_scenario_path_in_the_cwd_wins_over_a_builtin_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    builtin = paths.SCENARIOS_DIR / "valkyrie_stand.yaml"
    assert paths.resolve_scenario("valkyrie_stand") == builtin.resolve()
    assert paths.resolve_scenario("valkyrie_stand.yaml") == builtin.resolve()
    assert paths.resolve_scenario("scenarios/valkyrie_stand.yaml") == builtin.resolve()
    (tmp_path / "scenarios").mkdir()
    mine = tmp_path / "scenarios" / "valkyrie_stand.yaml"
    mine.write_text("robot: valkyrie_scale\n")
    assert paths.resolve_scenario("scenarios/valkyrie_stand.yaml") == mine.resolve()
    (tmp_path / "valkyrie_stand.yaml").write_text("robot: valkyrie_scale\n")
    assert paths.resolve_scenario("valkyrie_stand.yaml") == (tmp_path / "valkyrie_stand.yaml")
    assert paths.resolve_scenario("nope") == paths.Path("nope")  # left for the reader to report


def test_builtin_baseline_by_name_from_another_directory(tmp_path, monkeypatch):
    from vhip_wbc.search.baseline import load_baseline

    monkeypatch.chdir(tmp_path)
    base = load_baseline(paths.resolve_baseline("valkyrie_scale"))
    assert base.spec.scenario == "../../scenarios/valkyrie_rear_default.yaml"
    assert base.scenario_path == (paths.SCENARIOS_DIR / "valkyrie_rear_default.yaml").resolve()


def test_baseline_stores_the_scenario_relative_to_itself(tmp_path):
    from vhip_wbc.search.baseline import Baseline, load_baseline, relative_to_baseline

    scen = tmp_path / "scen" / "s.yaml"
    scen.parent.mkdir()
    scen.write_text("robot: x\n")
    where = tmp_path / "ci" / "baselines" / "b.json"
    assert relative_to_baseline(scen, where) == "../../scen/s.yaml"
    src = json.loads((paths.BASELINES_DIR / "valkyrie_scale.json").read_text())
    legacy = {**src, "scenario": "scenarios/valkyrie_rear_default.yaml"}  # older, repo-relative
    (tmp_path / "legacy.json").write_text(json.dumps(legacy))
    old: Baseline = load_baseline(tmp_path / "legacy.json")
    assert old.scenario_path == (paths.SCENARIOS_DIR / "valkyrie_rear_default.yaml").resolve()


def test_missing_robots_extra_is_named_in_one_line(monkeypatch, capsys):
    from vhip_wbc.robot import urdf_import

    real = importlib.metadata.distribution

    def fake(name):
        if name == "example-robot-data":
            raise importlib.metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(importlib.metadata, "distribution", fake)
    urdf_import.share_dir.cache_clear()
    try:
        rc = main(["bench", "--robot", "talos"])
    finally:
        urdf_import.share_dir.cache_clear()
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "pip install 'vhip_wbc[robots]'" in err


@pytest.mark.parametrize("name", ["valkyrie_scale", "atlas_scale"])
def test_builtin_robots_are_listed(name):
    from vhip_wbc.robot.description import available_robots

    assert name in available_robots()
