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
from vhip_wbc.recording.rerun_replay import PLOTS, generic_series, load_replay_trials, plot_series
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
    extra = {key for t in load_replay_trials([logs["default"], logs["vertical_motion"]])
             for key in generic_series(t)}
    assert ("/qp", "iterations") in extra  # topics outside Fig. 5-3 get a plot of their own
    assert len(set(re.findall(r"/view/([0-9a-f-]+)/ViewContents", out))) == 2 + len(PLOTS) + len(extra)
    for topic, field in extra:
        path = "/topics" + topic + "/" + field
        assert [r for r, c in chunks[f"{path}/default"] if "Scalars:scalars" in c] == [N_TICKS]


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


def _one_line_error(capsys, command: str) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"vhip-wbc {command}: error: ")
    return lines[0]


# --------------------------------------------------------------------------------------
# Logs with only the guaranteed topics, plus a new controller topic


def test_log_with_only_the_guaranteed_topics_replays_and_plots_new_topics(logs, tmp_path):
    from vhip_wbc.recording.mcap_log import TrialLog, read_trial_log, write_trial_log
    from vhip_wbc.recording.rerun_replay import REQUIRED_FIELDS

    full = read_trial_log(logs["default"])
    n = full.n_ticks
    channels = {t: {f: full.channels[t][f] for f in fields} for t, fields in REQUIRED_FIELDS.items()}
    channels["/controller/gains"] = {"kp": np.linspace(0, 1, n), "k_xy": np.ones((n, 2)),
                                     "active": np.arange(n) % 2 == 0, "big": np.zeros((n, 40))}
    lean = TrialLog(full.time_s, channels, full.body_poses, full.metadata, full.attachments)
    path = write_trial_log(tmp_path / "lean.mcap", lean)
    rrd = tmp_path / "lean.rrd"
    assert main(["replay", str(path), "--save", str(rrd)]) == 0
    chunks = _chunks(rrd)
    timed = {e.rsplit("/", 1)[-1] for e, cs in chunks.items() if e.startswith("/default/balance/")
             and any(r == N_TICKS for r, _ in cs)}
    assert timed == {"com", "icp", "cop_measured", "support_polygon", "pendulum", "push"}
    plots = {e.split("/")[2] for e in chunks if e.startswith("/plots/")}
    assert plots == {"com_height", "cop_x", "tau_ankle_pitch", "tau_knee_pitch", "tau_hip_pitch"}
    for field in ("kp", "k_xy", "active"):
        assert [r for r, c in chunks[f"/topics/controller/gains/{field}/default"]
                if "Scalars:scalars" in c] == [N_TICKS]
    assert not any("big" in e for e in chunks)  # 40 columns: too wide to plot
    # the Foxglove view is written from the guaranteed topics alone
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert {"/scene/robot", "/scene/balance", "/joint_states"} <= topics


def test_a_log_lacking_a_guaranteed_field_is_named(logs, tmp_path, capsys):
    from vhip_wbc.recording.mcap_log import TrialLog, read_trial_log, write_trial_log

    full = read_trial_log(logs["default"])
    channels = {t: dict(f) for t, f in full.channels.items()}
    del channels["/cop"]["measured"]
    path = write_trial_log(tmp_path / "nocop.mcap",
                           TrialLog(full.time_s, channels, full.body_poses, full.metadata))
    assert main(["replay", str(path), "--save", str(tmp_path / "x.rrd")]) == 2
    assert "channel '/cop' lacks measured" in _one_line_error(capsys, "replay")


# --------------------------------------------------------------------------------------
# No display, --save onto a directory, failures leave nothing, corrupt chunks


def test_headless_replay_says_what_to_do_in_one_line_at_once(logs, tmp_path, monkeypatch, capsys):
    """Before reading any log or starting a viewer (no timing: a log that does not exist
    is never opened, and neither the reader nor the viewer is called)."""
    from vhip_wbc.recording import rerun_replay

    def never(*args, **kwargs):
        raise AssertionError("read a log or started a viewer before the display check")

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    for name in ("show_replay", "save_replay", "load_replay_trials"):
        monkeypatch.setattr(rerun_replay, name, never)
    assert main(["replay", str(logs["default"]), str(tmp_path / "missing.mcap")]) == 2
    line = _one_line_error(capsys, "replay")
    assert "no such log file" not in line
    assert "no display" in line and "--save OUT.rrd" in line and "rerun OUT.rrd" in line


def test_viewer_spawn_failure_is_one_line(logs, monkeypatch, capsys):
    import rerun as rr

    def no_viewer(self, **kwargs):
        raise FileNotFoundError("rerun: executable not found")

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(rr.RecordingStream, "spawn", no_viewer)
    assert main(["replay", str(logs["default"])]) == 2
    line = _one_line_error(capsys, "replay")
    assert "cannot spawn a Rerun viewer" in line and "--save OUT.rrd" in line
    assert main(["replay", str(logs["default"]), "--save", "a.rrd", "--connect", "x"]) == 2
    assert "not both" in _one_line_error(capsys, "replay")


def test_save_onto_a_directory_or_failing_leaves_nothing(logs, tmp_path, monkeypatch, capsys):
    target = tmp_path / "out.rrd"
    target.mkdir()
    assert main(["replay", str(logs["default"]), "--save", str(target)]) == 2
    assert "is a directory" in _one_line_error(capsys, "replay")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.rrd"]
    assert list(target.iterdir()) == []

    import rerun as rr

    out = tmp_path / "replay.rrd"
    stale = tmp_path / ".replay.rrd.tmp"  # the fixed name earlier versions used
    stale.write_bytes(b"someone else's")

    def disk_full(self, path, **kwargs):
        Path(path).write_bytes(b"half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(rr.RecordingStream, "save", disk_full)
    assert main(["replay", str(logs["default"]), "--save", str(out)]) == 2
    assert "No space left on device" in _one_line_error(capsys, "replay")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".replay.rrd.tmp", "out.rrd"]
    assert stale.read_bytes() == b"someone else's"
    monkeypatch.undo()
    assert main(["replay", str(logs["default"]), "--save", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [".replay.rrd.tmp", "out.rrd", "replay.rrd"]
    import os

    mask = os.umask(0o022)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask


@pytest.mark.parametrize("how, why", [("zstd_header", "ZstdError"), ("payload", "CRC mismatch"),
                                      ("overflow", "OverflowError")])
def test_corrupt_chunks_exit_2_for_replay_and_plot(logs, tmp_path, capsys, how, why):
    from tests.test_mcap_log import _corrupt

    bad = tmp_path / "bad.mcap"
    bad.write_bytes(_corrupt(logs["default"].read_bytes(), how))
    out = tmp_path / "out"
    out.mkdir()
    assert main(["replay", str(bad), "--save", str(out / "x.rrd")]) == 2
    line = _one_line_error(capsys, "replay")
    assert str(bad) in line and why in line
    assert main(["plot", str(bad), "--out", str(out)]) == 2
    line = _one_line_error(capsys, "plot")
    assert str(bad) in line and why in line
    assert list(out.iterdir()) == []


# --------------------------------------------------------------------------------------
# Meshes (Talos), and logs that replay without the robot's files


@pytest.fixture(scope="module")
def talos_log(tmp_path_factory) -> Path:
    from vhip_wbc.exceptions import RobotError
    from vhip_wbc.robot.description import load_description

    try:
        load_description("talos")  # converted from example-robot-data at first use
    except RobotError as exc:
        pytest.skip(f"talos unavailable: {exc}")
    out = tmp_path_factory.mktemp("talos")
    mapping = {"robot": "talos", "motion": "standing", "controller": {"type": "default"},
               "duration_s": 40 * 0.002,
               "push": {"direction_deg": 0, "normalized_impulse": 0.1, "duration_s": 0.02, "start_s": 0.02}}
    return Path(run_scenario_mapping(mapping, out_dir=out, log=True)["mcap"])


def _moved(log, tmp_path: Path) -> str:
    """The log's MJCF as on another machine: every mesh file path points nowhere."""
    mjcf = log.metadata["robot_mjcf"]
    files = set(re.findall(r'file="([^"]+)"', mjcf))
    assert files and all(Path(f).is_absolute() for f in files)
    for f in files:
        mjcf = mjcf.replace(f'file="{f}"', f'file="{tmp_path / "gone" / Path(f).name}"')
    return mjcf


def test_talos_meshes_replay_from_the_log_alone(talos_log, tmp_path, capsys):
    import mujoco

    from vhip_wbc.recording.mcap_log import TrialLog, read_trial_log, trial_metadata, write_trial_log

    log = read_trial_log(talos_log)
    m = mujoco.MjModel.from_xml_string(log.metadata["robot_mjcf"])  # the oracle, from the robot files
    mesh_geoms = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    assert len(mesh_geoms) >= 37

    # "another machine": the MJCF's mesh files do not exist
    moved = _moved(log, tmp_path)
    with pytest.raises(ValueError):
        mujoco.MjModel.from_xml_string(moved)
    meta = trial_metadata(log.metadata["scenario"], moved, log.metadata["result"],
                          **{k: v for k, v in log.metadata.items()
                             if k not in ("scenario", "robot_mjcf", "robot_mjcf_sha256", "result")})
    relocated = write_trial_log(tmp_path / "elsewhere.mcap",
                                TrialLog(log.time_s, log.channels, log.body_poses, meta, log.attachments))
    rrd = tmp_path / "talos.rrd"
    assert main(["replay", str(relocated), "--save", str(rrd)]) == 0
    chunks = _chunks(rrd)
    geoms = {e: cs for e, cs in chunks.items() if e.startswith("/default/robot/") and e.count("/") == 4}
    assert len(geoms) == len(robot_geoms)
    meshes = [e for e, cs in geoms.items() if any("Mesh3D:vertex_positions" in c for _, c in cs)]
    assert len(meshes) == len(mesh_geoms)

    # each Mesh3D is MuJoCo's compiled mesh (from the log's geometry, not the robot files)
    from vhip_wbc.recording.rerun_replay import _primitive

    geo = read_trial_log(relocated).geometry()
    for g in mesh_geoms[:5]:
        mesh = _primitive(geo, g)
        verts = np.array(mesh.vertex_positions.as_arrow_array().to_numpy(zero_copy_only=False).tolist())
        faces = np.array(mesh.triangle_indices.as_arrow_array().to_numpy(zero_copy_only=False).tolist())
        k = m.geom_dataid[g]
        v0, f0 = m.mesh_vertadr[k], m.mesh_faceadr[k]
        np.testing.assert_array_equal(verts, m.mesh_vert[v0:v0 + m.mesh_vertnum[k]])
        np.testing.assert_array_equal(faces, m.mesh_face[f0:f0 + m.mesh_facenum[k]])

    # an old-style log (no geometry attachment) on that machine: one line, exit 2
    old = write_trial_log(tmp_path / "old.mcap", TrialLog(log.time_s, log.channels, log.body_poses, meta))
    assert read_trial_log(old).attachments == {}  # the moved MJCF does not compile: none written
    capsys.readouterr()
    assert main(["replay", str(old), "--save", str(tmp_path / "old.rrd")]) == 2
    line = _one_line_error(capsys, "replay")
    assert "no robot geometry" in line and "does not compile" in line and str(old) in line
    assert not (tmp_path / "old.rrd").exists()


def test_connect_to_no_viewer_is_one_line(logs, capsys):
    import socket

    with socket.socket() as s:  # a free local port that nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main(["replay", str(logs["default"]), "--connect", f"rerun+http://127.0.0.1:{port}/proxy"]) == 2
    line = _one_line_error(capsys, "replay")
    assert f"no Rerun viewer reachable at 127.0.0.1:{port}" in line and "--save OUT.rrd" in line
    assert main(["replay", str(logs["default"]), "--connect", "http//nonsense"]) == 2
    assert "expected rerun+http://HOST:PORT/proxy" in _one_line_error(capsys, "replay")
