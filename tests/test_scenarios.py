"""Every scenario file shipped in scenarios/ loads and runs (issue 4)."""

from __future__ import annotations

import pytest

from vhip_wbc.paths import SCENARIOS_DIR
from vhip_wbc.scenario import load_scenario
from vhip_wbc.trial import run_trial

FILES = sorted(SCENARIOS_DIR.glob("*.yaml"))


def test_there_are_scenarios():
    assert len(FILES) >= 7


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_scenario_runs(path):
    scenario = load_scenario(path)
    if scenario.motion != "standing":
        pytest.skip("walking scenarios are run by tests/test_walking*.py")
    scenario = load_scenario(path, [f"duration_s={min(scenario.duration_s, 2.5)}"])
    result = run_trial(scenario)
    assert result.ticks > 0
    assert result.reason in {"recovered", "not_settled", "pelvis_low", "body_contact", "foot_tipped",
                             "foot_slipped"}
    if scenario.push is None:
        assert result.recovered
    else:
        assert result.impulse_ns > 0
