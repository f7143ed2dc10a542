"""`vhip-wbc trial` / `search` bad input: one line naming file and field, exit 2, nothing written."""

from __future__ import annotations

import pytest

from vhip_wbc.cli import main
from vhip_wbc.paths import SCENARIOS_DIR

SCENARIO = str(SCENARIOS_DIR / "valkyrie_rear_default.yaml")


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        (["robot=nobot"], "robot"),
        (["push.direction_deg=400"], "push.direction_deg"),
        (["push.colour=red"], "push.colour"),
        (["controller.type=fancy"], "controller.type"),
        (["controller.type=vertical_motion", "controller.alpha=1.5"], "controller.alpha"),
        (["controller.type=vertical_motion", "controller.z_max_m=0.9"], "controller.z_max_m"),
        (["duration_s=-1"], "duration_s"),
    ],
)
def test_bad_scenario_values_are_one_line_exit_2(tmp_path, capsys, overrides, field):
    out = tmp_path / "runs"
    args = ["trial", SCENARIO, "--out", str(out)]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "valkyrie_rear_default.yaml" in err and f"{field}:" in err
    assert not out.exists()


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["trial", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "nope.yaml: no such file" in err and "\n" not in err


def test_search_with_unknown_robot_touches_nothing(tmp_path, capsys):
    out = tmp_path / "search"
    assert main(["search", SCENARIO, "--set", "robot=nobot", "--directions", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "robot:" in err and "unknown robot 'nobot'" in err and "\n" not in err
    assert not out.exists()
