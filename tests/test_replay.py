"""Rerun replay: the .rrd of short trials read back with the ``rerun rrd`` CLI; bad logs."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vhip_wbc.cli import main
from vhip_wbc.recording.rerun_replay import PLOTS, load_replay_trials, plot_series
from vhip_wbc.trial import run_scenario_mapping

N_TICKS = 300


def _mapping(controller: str, impulse: float = 0.2) -> dict:
    return {
        "robot": "valkyrie_scale", "motion": "standing", "controller": {"type": controller},
        "duration_s": N_TICKS * 0.002,
        "push": {"direction_deg": 0, "normalized_impulse": impulse, "duration_s": 0.15,
                 "start_s": 0.2},
    }


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("runs")
    return {c: Path(run_scenario_mapping(_mapping(c), out_dir=out, log=True)["mcap"])
            for c in ("default", "vertical_motion")}


def _rerun() -> str:
    exe = Path(sys.executable).with_name("rerun")
    found = str(exe) if exe.exists() else shutil.which("rerun")
    if found is None:
        pytest.skip("the rerun CLI is not installed")
    return found


def _chunks(rrd: Path) -> dict[str, list[tuple[int, str]]]:
    """entity path -> [(rows, data columns)] from `rerun rrd print`."""
    out = subprocess.run([_rerun(), "rrd", "print", str(rrd)], capture_output=True, text=True,
                         check=True).stdout
    chunks: dict[str, list[tuple[int, str]]] = {}
    for m in re.finditer(r"with (\d+) rows \([^)]*\) - (\S+) - data columns: \[([^\]]*)\]", out):
        chunks.setdefault(m.group(2), []).append((int(m.group(1)), m.group(3)))
    return chunks


def test_replay_rrd_has_robot_markers_plots_and_one_frame_per_tick(logs, tmp_path):
    rrd = tmp_path / "cmp.rrd"
    assert main(["replay", str(logs["default"]), str(logs["vertical_motion"]),
                 "--save", str(rrd)]) == 0
    verify = subprocess.run([_rerun(), "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    chunks = _chunks(rrd)

    import mujoco

    from vhip_wbc.robot.description import load_description

    m = mujoco.MjModel.from_xml_path(str(load_description("valkyrie_scale").mjcf_path))
    bodies = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)]
    robot_geoms = sum(1 for g in range(m.ngeom) if m.geom_bodyid[g] != 0)
    for root in ("default", "vertical_motion"):
        # every body: one Transform3D column, one row per tick
        for body in bodies:
            (rows, cols), = chunks[f"/{root}/robot/{body}"]
            assert rows == N_TICKS and "Transform3D:translation" in cols and "quaternion" in cols
        # every robot geom once, static, with its pose in the body and a primitive
        geoms = [e for e in chunks if e.startswith(f"/{root}/robot/") and e.count("/") == 4]
        assert len(geoms) == robot_geoms
        assert all(chunks[e][0][0] == 1 for e in geoms)
        assert any("Boxes3D:half_sizes" in chunks[e][0][1] for e in geoms)
        assert any("Cylinders3D:lengths" in chunks[e][0][1] for e in geoms)
        assert "Boxes3D:half_sizes" in chunks[f"/{root}/floor"][0][1]
        for marker, comp in (("com", "Points3D:positions"), ("icp", "Points3D:positions"),
                             ("icp_ref", "Points3D:positions"),
                             ("cop_desired", "Points3D:positions"),
                             ("cop_measured", "Points3D:positions"),
                             ("support_polygon", "LineStrips3D:strips"),
                             ("pendulum", "LineStrips3D:strips"),
                             ("push", "Arrows3D:vectors")):
            timed = [r for r, c in chunks[f"/{root}/balance/{marker}"] if comp in c]
            assert timed == [N_TICKS], (root, marker)
        for plot, _ in PLOTS:
            timed = [r for r, c in chunks[f"/plots/{plot}/{root}"] if "Scalars:scalars" in c]
            assert timed == [N_TICKS], (root, plot)
    # a blueprint: 2 side-by-side 3D views and one time-series view per plot
    out = subprocess.run([_rerun(), "rrd", "print", "-v", str(rrd)], capture_output=True,
                         text=True, check=True).stdout
    assert len(set(re.findall(r"/view/([0-9a-f-]+)/EyeControls3D", out))) == 2
    assert len(set(re.findall(r"/view/([0-9a-f-]+)/ViewContents", out))) == 2 + len(PLOTS)


def test_plot_series_are_the_fig_5_3_rows(logs):
    (trial,) = load_replay_trials([logs["vertical_motion"]])
    series = plot_series(trial)
    assert set(series) == {p for p, _ in PLOTS}
    names, values = series["com_height"]
    assert names == ["z", "z0", "z_max"] and values.shape == (N_TICKS, 3)
    assert values[0, 1] == 1.0 and values[0, 2] == 1.065
    np.testing.assert_array_equal(values[:, 0], trial.log.channels["/com"]["position"][:, 2])
    names, values = series["ldot_z"]
    np.testing.assert_array_equal(values[:, 1], trial.log.channels["/momentum"]["ldot_achieved"][:, 2])


def test_same_controller_twice_gets_distinct_roots(logs):
    trials = load_replay_trials([logs["default"], logs["default"]])
    assert [t.root for t in trials] == ["default_i_0_200", "default_i_0_200_2"]


def test_missing_truncated_and_foreign_logs_exit_2(logs, tmp_path, capsys):
    missing = tmp_path / "nope.mcap"
    data = logs["default"].read_bytes()
    truncated = tmp_path / "cut.mcap"
    truncated.write_bytes(data[: len(data) // 2])
    text = tmp_path / "notes.mcap"
    text.write_text("not a log\n")
    foreign = tmp_path / "foreign.mcap"
    from mcap.writer import Writer

    with open(foreign, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("Thing", "jsonschema", b"{}")
        cid = w.register_channel("/thing", "json", sid)
        w.add_message(cid, 0, b"{}", 0)
        w.finish()
    cases = [(missing, "no such log file"), (truncated, "truncated"),
             (text, "not an MCAP file"), (foreign, "foreign MCAP")]
    for path, why in cases:
        out_rrd = tmp_path / "x.rrd"
        assert main(["replay", str(logs["default"]), str(path), "--save", str(out_rrd)]) == 2
        err = capsys.readouterr().err
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert lines[0].startswith("vhip-wbc replay: error: ") and str(path) in lines[0]
        assert why in lines[0]
        assert not out_rrd.exists()
