"""`vhip-wbc plot`: thesis-style PNGs from logs and search results; bad input exits 2."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from vhip_wbc.cli import main
from vhip_wbc.recording.plots import CONTROLLER_COLORS, load_plot_trials, read_search_records
from vhip_wbc.trial import run_scenario_mapping


def _mapping(controller: str, impulse: float) -> dict:
    return {
        "robot": "valkyrie_scale", "motion": "standing", "controller": {"type": controller},
        "duration_s": 0.6,
        "push": {"direction_deg": 0, "normalized_impulse": impulse, "duration_s": 0.15,
                 "start_s": 0.2},
    }


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> list[Path]:
    out = tmp_path_factory.mktemp("runs")
    return [Path(run_scenario_mapping(_mapping(c, i), out_dir=out, log=True)["mcap"])
            for c, i in (("default", 0.2), ("vertical_motion", 0.2), ("default", 0.22))]


def _has_color(png: Path, rgb: tuple[float, float, float], tol: float = 0.08) -> bool:
    img = mpimg.imread(png)[..., :3]
    return bool(np.any(np.all(np.abs(img - np.asarray(rgb)) < tol, axis=-1)))


TAB_BLUE = (0x1F / 255, 0x77 / 255, 0xB4 / 255)


def test_styles_follow_the_thesis(logs):
    trials = load_plot_trials(logs)
    assert [t.color for t in trials] == ["black", "tab:blue", "black"]
    assert CONTROLLER_COLORS == {"default": "black", "vertical_motion": "tab:blue"}
    # per controller the smaller push solid, the larger dotted (Fig. 5-2)
    assert [t.linestyle for t in trials] == ["-", "-", ":"]
    assert trials[2].label == "default i=0.220"


def test_phase_and_time_pngs(logs, tmp_path, capsys):
    assert main(["plot", *map(str, logs), "--out", str(tmp_path)]) == 0
    written = capsys.readouterr().out.split()
    assert str(tmp_path / "phase.png") in written and str(tmp_path / "time_response.png") in written
    for name, (w, h) in (("phase.png", (660, 540)), ("time_response.png", (1200, 1302))):
        img = mpimg.imread(tmp_path / name)
        assert img.shape[:2] == (h, w)
        assert _has_color(tmp_path / name, (0.0, 0.0, 0.0))  # default in black
        assert _has_color(tmp_path / name, TAB_BLUE)  # vertical motion in blue
    assert not list(tmp_path.glob(".*tmp*"))


def test_polar_from_search_results(tmp_path, capsys):
    records = [{"direction_deg": d, "controller": c, "max_normalized_impulse": i * s}
               for d in range(0, 360, 45) for c, s in (("default", 1.0), ("vertical_motion", 1.09))
               for i in (0.27,)]
    results = tmp_path / "results.json"
    results.write_text(json.dumps({"results": records, "gains": []}))
    assert read_search_records(results) == records
    assert main(["plot", "--results", str(results), "--out", str(tmp_path / "f")]) == 0
    png = tmp_path / "f" / "polar.png"
    assert png.is_file() and _has_color(png, TAB_BLUE) and _has_color(png, (0.0, 0.0, 0.0))
    assert capsys.readouterr().out.strip() == f"wrote {png}"


def test_bad_input_is_one_line_exit_2(logs, tmp_path, capsys):
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{")
    no_fields = tmp_path / "nofields.json"
    no_fields.write_text(json.dumps({"results": [{"direction_deg": 0}]}))
    cut = tmp_path / "cut.mcap"
    data = logs[0].read_bytes()
    cut.write_bytes(data[: len(data) // 3])
    cases = [
        (["plot", str(tmp_path / "none.mcap")], "no such log file"),
        (["plot", str(cut)], "truncated"),
        (["plot", "--results", str(bad_json)], "not JSON"),
        (["plot", "--results", str(no_fields)], "record 0 lacks"),
        (["plot"], "nothing to plot"),
        (["plot", "--only", "polar", str(logs[0])], "needs --results"),
    ]
    for argv, why in cases:
        assert main([*argv, "--out", str(tmp_path / "o")]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("vhip-wbc plot: error: ") and why in err[0], err
    assert not (tmp_path / "o").exists()


def test_push_time_is_the_first_tick_with_a_push_force(logs):
    """A standing log: the scenario's start_s (0.2 s) is where the force begins; a
    walking push, placed by step and support fraction, is found the same way."""
    from vhip_wbc.recording.plots import _push_time

    t = load_plot_trials(logs[:1])[0]
    assert _push_time(t) == pytest.approx(0.2, abs=0.0025)
    force = t.log.channels["/push"]["force"]
    force[:] = 0.0
    force[150:165, 0] = 100.0  # as if pushed at tick 150 (0.3 s)
    assert _push_time(t) == pytest.approx(float(t.log.time_s[150]))
