"""A trial's recording → MCAP log → arrays: content checked against the trial's result."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import yaml

from vhip_wbc.control.height import HeightPhase
from vhip_wbc.exceptions import LogFileError
from vhip_wbc.recording.trial_log import (
    REQUIRED_FIELDS,
    joint_column,
    read_trial_recording,
    trial_info,
)
from vhip_wbc.robot.description import load_description
from vhip_wbc.trial import run_scenario_mapping

PUSH_START_S, PUSH_S = 0.3, 0.15
MAPPING = {
    "robot": "valkyrie_scale",
    "motion": "standing",
    "controller": {"type": "vertical_motion"},
    "duration_s": 1.0,
    "push": {"direction_deg": 0, "normalized_impulse": 0.2, "duration_s": PUSH_S,
             "start_s": PUSH_START_S},
}


@pytest.fixture(scope="module")
def logged_trial(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    result = run_scenario_mapping(MAPPING, out_dir=out, log=True)
    return result, read_trial_recording(result["mcap"])


def test_log_is_named_after_the_trial_and_holds_every_tick(logged_trial):
    result, log = logged_trial
    name = result["mcap"].rsplit("/", 1)[-1]
    assert name.startswith("valkyrie_scale_vertical_motion_0deg_0.200_") and name.endswith(".mcap")
    assert log.n_ticks == result["ticks"] == 500
    np.testing.assert_allclose(log.time_s, np.arange(500) * 0.002, atol=1e-9)
    for topic, fields in REQUIRED_FIELDS.items():
        for f in fields:
            assert log.channels[topic][f].shape[0] == 500, (topic, f)


def test_logged_com_is_mujocos(logged_trial):
    """The logged CoM (the harness's Pinocchio pass, whose heights make the result's
    max_com_height_m) is MuJoCo's subtree CoM of the logged MuJoCo state, every 25 ticks."""
    import mujoco

    _, log = logged_trial
    m = mujoco.MjModel.from_xml_string(log.metadata["robot_mjcf"])
    d = mujoco.MjData(m)
    qpos, com = log.channels["/state"]["qpos"], log.channels["/com"]["position"]
    for k in range(0, log.n_ticks, 25):
        d.qpos[:] = qpos[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        np.testing.assert_allclose(com[k], d.subtree_com[1], atol=1e-9)
    assert np.ptp(com[:, 0]) > 0.01  # the push moved it: not a check at rest only


def test_log_agrees_with_the_result(logged_trial):
    result, log = logged_trial
    com = log.channels["/com"]["position"]
    assert com[:, 2].max() == result["max_com_height_m"]
    assert com[:, 2].min() == result["min_com_height_m"]
    assert log.channels["/icp"]["error"].max() == result["max_icp_error_m"]
    assert log.channels["/polygon"]["margin"].min() == result["min_polygon_margin_m"]
    assert int(log.channels["/qp"]["iterations"].max()) == result["qp_max_iterations"]
    assert log.channels["/height"]["phase"].dtype.kind == "i"
    phase = log.channels["/height"]["phase"]
    assert set(np.unique(phase)) <= {int(p) for p in HeightPhase}
    # the law's first BANG_UP tick is the result's bang_up_s (None: it never fired)
    up = np.flatnonzero(phase == HeightPhase.BANG_UP)
    if result["bang_up_s"] is None:
        assert len(up) == 0
    else:
        assert log.time_s[up[0]] == pytest.approx(result["bang_up_s"], abs=1e-9)
    # CoM velocity is the derivative of the CoM position (to the 2 ms tick)
    v_fd = np.gradient(com[:, 0], log.time_s)
    vx = log.channels["/com"]["velocity"][:, 0]
    assert np.max(np.abs(v_fd[5:-5] - vx[5:-5])) < 0.02 * max(np.abs(vx).max(), 1e-3) + 1e-3


def test_push_force_nonzero_exactly_during_the_push(logged_trial):
    result, log = logged_trial
    t = log.time_s
    f = log.channels["/push"]["force"]
    inside = (t >= PUSH_START_S - 1e-9) & (t < PUSH_START_S + PUSH_S - 1e-9)
    assert np.all(np.linalg.norm(f[inside], axis=1) > 0)
    assert np.all(f[~inside] == 0.0)
    assert inside.sum() == round(PUSH_S / 0.002)
    # constant force from behind (+x) of the magnitude the result reports
    np.testing.assert_allclose(f[inside], [[result["push_force_n"], 0.0, 0.0]] * inside.sum(),
                               atol=1e-9)
    impulse = f[inside, 0].sum() * 0.002
    assert impulse == pytest.approx(result["impulse_ns"], rel=1e-9)


def test_metadata_round_trips(logged_trial):
    result, log = logged_trial
    meta = log.metadata
    assert yaml.safe_load(meta["scenario"]) == MAPPING
    desc = load_description("valkyrie_scale")
    text = desc.mjcf_path.read_text()
    assert meta["robot_mjcf"] == text
    assert meta["robot_mjcf_sha256"] == hashlib.sha256(text.encode()).hexdigest()
    stored = json.loads(meta["result"])
    assert stored["ticks"] == result["ticks"] and stored["mcap"] == result["mcap"]
    assert stored["max_com_height_m"] == result["max_com_height_m"]
    info = trial_info(log)
    assert info.robot == "valkyrie_scale" and info.controller == "vertical_motion"
    assert info.z0_m == desc.z0_m and info.z_max_m == desc.z_max_m
    assert info.push_start_s == PUSH_START_S
    assert info.normalized_impulse == pytest.approx(0.2)
    assert len(info.joint_names) == log.channels["/torque"]["applied"].shape[1]


def test_body_poses_and_torques(logged_trial):
    _, log = logged_trial
    assert "world" not in log.body_poses
    assert {"pelvis", "torso", "left_foot", "right_foot"} <= set(log.body_poses)
    pos, quat = log.body_poses["pelvis"]
    assert pos.shape == (500, 3) and quat.shape == (500, 4)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-9)
    # the pelvis pose equals the free joint's configuration (MuJoCo qpos [p, q_wxyz])
    qpos = log.channels["/state"]["qpos"]
    np.testing.assert_allclose(pos, qpos[:, :3], atol=1e-9)
    np.testing.assert_allclose(quat, qpos[:, 3:7], atol=1e-9)
    tau = joint_column(log, "left_knee_pitch")
    assert tau.shape == (500,) and np.all(np.isfinite(tau)) and np.abs(tau).max() > 10.0


def test_support_polygon_contains_the_feet(logged_trial):
    _, log = logged_trial
    verts = log.channels["/polygon"]["vertices"]
    counts = log.channels["/polygon"]["n_vertices"]
    pts = log.channels["/contact"]["points"]
    assert verts.shape == (500, 9, 2)
    assert np.all((counts >= 4) & (counts <= 8))
    for i in (0, 250, 499):  # closed: padded with the first vertex
        np.testing.assert_allclose(verts[i, counts[i]:], np.broadcast_to(verts[i, 0], (9 - counts[i], 2)))
        assert verts[i, :, 0].max() == pytest.approx(pts[i, :, 0].max())
        assert verts[i, :, 1].min() == pytest.approx(pts[i, :, 1].min())


def test_foreign_log_is_refused(tmp_path):
    from vhip_wbc.recording.mcap_log import TrialLog, write_trial_log

    n = 3
    path = write_trial_log(tmp_path / "other.mcap", TrialLog(
        time_s=np.arange(n) * 0.1, channels={"/x": {"a": np.zeros(n)}}, body_poses={},
        metadata={"who": "someone else"}))
    with pytest.raises(LogFileError, match="no channel '/state'"):
        read_trial_recording(path)


def test_polygon_of_the_feet_in_contact_only():
    from vhip_wbc.recording.trial_log import polygon_columns

    left = np.array([[0.15, 0.2, 0.0], [0.15, 0.06, 0.0], [-0.09, 0.06, 0.0], [-0.09, 0.2, 0.0]])
    right = left - [0.1, 0.26, 0.0]  # staggered: the two-foot hull has 6 vertices
    pts = np.broadcast_to(np.vstack([left, right]), (3, 8, 3))
    verts, counts = polygon_columns(pts, np.array([[1, 1], [0, 1], [0, 0]]))
    assert counts.tolist() == [6, 4, 6]  # no foot in contact: every point counts
    np.testing.assert_allclose(np.sort(verts[1, :4, 1]), [-0.2, -0.2, -0.06, -0.06])
    np.testing.assert_allclose(verts[1, 4], verts[1, 0])
