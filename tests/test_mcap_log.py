"""MCAP trial log: round trip, standard readers, protobuf schemas, atomicity, bad files."""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2
from mcap.reader import make_reader
from mcap.writer import Writer

from vhip_wbc.exceptions import LogFileError
from vhip_wbc.recording import mcap_log
from vhip_wbc.recording.mcap_log import (
    BODY_POSES_TOPIC,
    TrialLog,
    read_trial_log,
    trial_metadata,
    write_trial_log,
)
from vhip_wbc.recording.schemas import RowBytes, varint_columns


def make_log(n: int = 60, n_bodies: int = 3, seed: int = 1) -> TrialLog:
    rng = np.random.default_rng(seed)
    t = np.cumsum(np.full(n, 0.002)) - 0.002  # accumulated like MuJoCo's d.time
    qpos = rng.standard_normal((n, 37))
    qpos[5, 3] = np.nan  # a failing controller's NaN is recorded, not rejected
    channels = {
        "/state": {"qpos": qpos, "qvel": rng.standard_normal((n, 36))},
        "/torque": {
            "desired": rng.standard_normal((n, 30)),
            "applied": rng.standard_normal((n, 30)),
        },
        "/com": {"position_m": rng.standard_normal((n, 3)), "height_m": rng.standard_normal(n)},
        "/height": {
            "phase": rng.integers(0, 5, n),
            "zdd_d": rng.standard_normal(n),
            "active": rng.integers(0, 2, n).astype(bool),
        },
        "/qp": {
            "status": rng.integers(-3, 3, n).astype(np.int32),
            "iterations": rng.integers(0, 1 << 40, n),
            "solve_time_s": rng.random(n).astype(np.float32),
        },
        "/contact": {"forces_n": rng.standard_normal((n, 8, 3)), "empty": np.zeros((n, 0))},
        "push": {"force_n": rng.standard_normal((n, 3))},
    }
    quat = rng.standard_normal((n, n_bodies, 4))
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    pos = rng.standard_normal((n, n_bodies, 3))
    names = ["pelvis", "left_foot_with_a_rather_long_name_" + "x" * 120, "torso"][:n_bodies]
    body_poses = {name: (pos[:, b].copy(), quat[:, b].copy()) for b, name in enumerate(names)}
    meta = trial_metadata("robot: biped\npush: {direction_deg: 0}\n", "<mujoco model='m'/>", json.dumps({"ok": 1}))
    return TrialLog(time_s=t, channels=channels, body_poses=body_poses, metadata=meta)


def assert_logs_equal(a: TrialLog, b: TrialLog) -> None:
    np.testing.assert_array_equal(a.time_s, b.time_s)
    assert a.time_s.dtype == b.time_s.dtype
    assert list(a.channels) == list(b.channels)
    for topic, fields in a.channels.items():
        assert list(fields) == list(b.channels[topic]), topic
        for name, value in fields.items():
            got = b.channels[topic][name]
            assert got.dtype == np.asarray(value).dtype, (topic, name)
            assert got.shape == np.shape(value), (topic, name)
            np.testing.assert_array_equal(got, value, err_msg=f"{topic}.{name}")
    assert list(a.body_poses) == list(b.body_poses)
    for name, (pos, quat) in a.body_poses.items():
        np.testing.assert_array_equal(b.body_poses[name][0], pos)
        np.testing.assert_array_equal(b.body_poses[name][1], quat)
    assert a.metadata == b.metadata


def test_round_trip_is_exact(tmp_path):
    log = make_log()
    path = write_trial_log(tmp_path / "trial.mcap", log)
    assert path == tmp_path / "trial.mcap"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.mcap"]
    assert_logs_equal(log, read_trial_log(path))


def test_round_trip_many_chunks(tmp_path):
    log = make_log(n=2000, n_bodies=3)
    path = write_trial_log(tmp_path / "long.mcap", log)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert len(summary.chunk_indexes) > 1
    assert_logs_equal(log, read_trial_log(path))


def test_round_trip_empty_trial(tmp_path):
    log = TrialLog(
        np.zeros(0),
        {"/a": {"x": np.zeros((0, 3)), "i": np.zeros(0, dtype=np.int64)}},
        {"pelvis": (np.zeros((0, 3)), np.zeros((0, 4)))},
        {"result": "{}"},
    )
    assert_logs_equal(log, read_trial_log(write_trial_log(tmp_path / "empty.mcap", log)))


def test_standard_reader_and_protobuf_schemas(tmp_path):
    log = make_log()
    n = log.n_ticks
    path = write_trial_log(tmp_path / "trial.mcap", log)
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary.statistics.message_count == n * (len(log.channels) + 1)
        assert {c.topic for c in summary.channels.values()} == {*log.channels, BODY_POSES_TOPIC}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["vhip_wbc"] == log.metadata
        pool = descriptor_pool.DescriptorPool()
        classes = {}
        for schema in summary.schemas.values():
            assert schema.encoding == "protobuf"
            fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
            names = [f.name for f in fds.file]
            assert "google/protobuf/timestamp.proto" in names
            for fdp in fds.file:
                try:
                    pool.FindFileByName(fdp.name)
                except KeyError:
                    pool.Add(fdp)
            desc = pool.FindMessageTypeByName(schema.name)
            classes[schema.id] = message_factory.GetMessageClass(desc)
        seen: dict[str, list] = {}
        last = -1
        for schema, channel, message in reader.iter_messages():
            assert message.log_time == message.publish_time >= last
            last = message.log_time
            msg = classes[schema.id].FromString(message.data)
            seen.setdefault(channel.topic, []).append((message, msg))

    assert all(len(v) == n for v in seen.values())
    # Every channel message carries its tick's time, as a Timestamp and as a double.
    for message, msg in seen["/qp"]:
        stamp = msg.timestamp.seconds * 1_000_000_000 + msg.timestamp.nanos
        assert stamp == message.log_time
    k = 7
    message, msg = seen["/state"][k]
    assert message.sequence == k
    assert msg.time_s == log.time_s[k]
    np.testing.assert_array_equal(list(msg.qvel), log.channels["/state"]["qvel"][k])
    _, msg = seen["/qp"][k]
    assert msg.status == log.channels["/qp"]["status"][k]
    assert msg.iterations == log.channels["/qp"]["iterations"][k]
    _, msg = seen["/contact"][k]
    np.testing.assert_array_equal(list(msg.forces_n), log.channels["/contact"]["forces_n"][k].ravel())
    # Body poses: foxglove.FrameTransforms, quaternions x, y, z, w.
    schema_names = {s.name for s in summary.schemas.values()}
    assert "foxglove.FrameTransforms" in schema_names
    _, tfs = seen[BODY_POSES_TOPIC][k]
    assert [tf.child_frame_id for tf in tfs.transforms] == list(log.body_poses)
    tf = tfs.transforms[1]
    assert tf.parent_frame_id == "world"
    pos, quat = log.body_poses[tf.child_frame_id]
    assert [tf.translation.x, tf.translation.y, tf.translation.z] == list(pos[k])
    assert [tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z] == list(quat[k])
    assert tf.timestamp.seconds * 10**9 + tf.timestamp.nanos == round(log.time_s[k] * 1e9)


def test_varints_match_protobuf():
    values = np.array([0, 1, 127, 128, 300, 16383, 16384, 2**31, 2**62 + 12345, 2**63 - 1])
    rows = RowBytes(len(values)).const(b"\x08").varint(values)
    data, offsets = rows.pack()
    for i, v in enumerate(values):
        ts = timestamp_pb2.Timestamp.FromString(data[offsets[i] : offsets[i + 1]])
        assert ts.seconds == v
        ref = timestamp_pb2.Timestamp(seconds=int(v)).SerializeToString()
        assert data[offsets[i] : offsets[i + 1]] == (ref or b"\x08\x00")  # proto3 omits 0
    matrix, lens = varint_columns(np.array([0, 127, 128]))
    assert lens.tolist() == [1, 1, 2]


def test_truncated_file_is_reported(tmp_path):
    path = write_trial_log(tmp_path / "trial.mcap", make_log())
    data = path.read_bytes()
    for cut in (len(data) // 2, len(data) - 1, 9):
        bad = tmp_path / f"cut{cut}.mcap"
        bad.write_bytes(data[:cut])
        with pytest.raises(LogFileError, match="truncated") as info:
            read_trial_log(bad)
        assert str(bad) in str(info.value)


def test_not_mcap_and_missing_file(tmp_path):
    text = tmp_path / "notes.mcap"
    text.write_text("hello, this is not MCAP\n" * 10)
    with pytest.raises(LogFileError, match="not an MCAP"):
        read_trial_log(text)
    with pytest.raises(LogFileError, match="no such log file"):
        read_trial_log(tmp_path / "missing.mcap")
    with pytest.raises(LogFileError):
        read_trial_log(tmp_path)  # a directory


def test_foreign_mcap_is_reported(tmp_path):
    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("other.Msg", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, 0, b"{}", 0)
        w.finish()
    with pytest.raises(LogFileError, match="foreign"):
        read_trial_log(path)
    # Our metadata but someone else's schema.
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("other.Msg", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, 0, b"{}", 0)
        w.add_metadata("vhip_wbc", {"scenario": ""})
        w.finish()
    with pytest.raises(LogFileError, match="foreign"):
        read_trial_log(path)


def test_inconsistent_log_leaves_nothing(tmp_path):
    log = make_log()
    bad_channels = dict(log.channels)
    bad_channels["/com"] = {"position_m": np.zeros((log.n_ticks - 1, 3))}
    bad = TrialLog(log.time_s, bad_channels, log.body_poses, log.metadata)
    path = tmp_path / "trial.mcap"
    with pytest.raises(ValueError, match="position_m"):
        write_trial_log(path, bad)
    assert list(tmp_path.iterdir()) == []
    for channels, match in (
        ({"/a": {"time_s": np.zeros(log.n_ticks)}}, "reserved"),
        ({"/a": {"bad name": np.zeros(log.n_ticks)}}, "identifier"),
        ({BODY_POSES_TOPIC: {"x": np.zeros(log.n_ticks)}}, "reserved"),
        ({"/a": {"s": np.array(["a"] * log.n_ticks)}}, "dtype"),
    ):
        with pytest.raises(ValueError, match=match):
            write_trial_log(path, TrialLog(log.time_s, channels, {}, {}))
    bad_pose = {"pelvis": (np.zeros((log.n_ticks, 3)), np.zeros((log.n_ticks, 3)))}
    with pytest.raises(ValueError, match="pelvis"):
        write_trial_log(path, TrialLog(log.time_s, log.channels, bad_pose, {}))
    assert list(tmp_path.iterdir()) == []


def test_failure_mid_write_keeps_the_old_log_and_no_tmp(tmp_path, monkeypatch):
    path = tmp_path / "trial.mcap"
    old = make_log(n=20, seed=3)
    write_trial_log(path, old)
    before = path.read_bytes()

    class Boom(RuntimeError):
        pass

    def explode(*args, **kwargs):
        raise Boom("disk full")

    monkeypatch.setattr(mcap_log, "Footer", explode)  # after every chunk was written
    with pytest.raises(Boom):
        write_trial_log(path, make_log(n=2000))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.mcap"]
    assert path.read_bytes() == before
    monkeypatch.undo()
    assert_logs_equal(old, read_trial_log(path))


def test_trial_metadata_hashes_the_mjcf():
    meta = trial_metadata("a: 1\n", "<mujoco/>")
    assert meta["robot_mjcf_sha256"] == hashlib.sha256(b"<mujoco/>").hexdigest()
    assert set(meta) == {"scenario", "robot_mjcf", "robot_mjcf_sha256", "vhip_wbc_version"}


# --------------------------------------------------------------------------------------
# Foxglove view (official schemas) and the robot geometry attachment

FOX_MJCF = """
<mujoco model="fox">
  <asset><mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05"/>
    <body name="base" pos="0 0 1">
      <freejoint/>
      <geom name="torso" type="box" size="0.1 0.05 0.2" pos="0 0 0.1" euler="0 0.3 0.2"/>
      <geom name="cap" type="capsule" size="0.03 0.1" pos="0.05 0 0" euler="0.4 0 0"/>
      <body name="arm" pos="0 0.1 0.2" euler="0.1 0 0">
        <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.1"/>
        <geom name="hand" type="mesh" mesh="tet" pos="0 0.05 0"/>
        <geom name="ball" type="sphere" size="0.02" pos="0 0 -0.1"/>
        <body name="fore" pos="0 0 -0.2">
          <joint name="elbow" type="hinge" axis="1 0 0" damping="0.1"/>
          <geom name="rod" type="cylinder" size="0.02 0.1" euler="0 1.2 0"/>
          <geom name="egg" type="ellipsoid" size="0.03 0.02 0.01" pos="0 0 -0.1" rgba="0 0 1 1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="shoulder"/><motor joint="elbow"/></actuator>
</mujoco>
"""
TET = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]])


def fox_trial(n: int = 40, seed: int = 2):
    """A simulated log of FOX_MJCF with the balance topics, and MuJoCo's geom poses per tick."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(FOX_MJCF)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    qpos, qvel, ctrl = np.empty((n, m.nq)), np.empty((n, m.nv)), rng.standard_normal((n, 2))
    xpos, xquat = np.empty((n, m.nbody, 3)), np.empty((n, m.nbody, 4))
    gpos, gmat = np.empty((n, m.ngeom, 3)), np.empty((n, m.ngeom, 9))
    for i in range(n):
        d.ctrl[:] = ctrl[i]
        mujoco.mj_step(m, d)
        mujoco.mj_kinematics(m, d)
        qpos[i], qvel[i] = d.qpos, d.qvel
        xpos[i], xquat[i], gpos[i], gmat[i] = d.xpos, d.xquat, d.geom_xpos, d.geom_xmat
    force = np.zeros((n, 3))
    force[10:20] = [120.0, -40.0, 0.0]
    verts = rng.standard_normal((n, 5, 2))
    verts[:, 4] = verts[:, 0]
    channels = {
        "/state": {"qpos": qpos, "qvel": qvel},
        "/torque": {"applied": ctrl},
        "/com": {"position": xpos[:, 1] + 0.01, "velocity": rng.standard_normal((n, 3))},
        "/icp": {"position": rng.standard_normal((n, 2)), "reference": rng.standard_normal((n, 2))},
        "/cop": {"measured": rng.standard_normal((n, 2))},
        "/polygon": {"vertices": verts, "n_vertices": np.full(n, 4), "margin": rng.random(n)},
        "/contact": {"mj_forces": np.zeros((n, 8, 3)), "points": np.zeros((n, 8, 3))},
        "/push": {"force": force, "point": xpos[:, 1] + [0.0, 0.0, 0.3]},
    }
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)]
    body_poses = {b: (xpos[:, k + 1].copy(), xquat[:, k + 1].copy()) for k, b in enumerate(names)}
    meta = trial_metadata("robot: fox\n", FOX_MJCF, "{}", joint_names=json.dumps(["shoulder", "elbow"]))
    log = TrialLog(time_s=np.arange(n) * 0.002, channels=channels, body_poses=body_poses, metadata=meta)
    return m, log, gpos, gmat.reshape(n, -1, 3, 3)


def _foxglove_messages(path):
    """topic → [decoded message] with the official foxglove classes; topic → schema name."""
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    classes = {"foxglove.SceneUpdate": SceneUpdate, "foxglove.JointStates": JointStates,
               "foxglove.FrameTransforms": FrameTransforms}
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        schemas = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        for schema, channel, message in reader.iter_messages():
            if schema.name in classes:
                out.setdefault(channel.topic, []).append(classes[schema.name].FromString(message.data))
    return out, schemas


def _quat_mat(q_xyzw) -> np.ndarray:
    import mujoco

    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.array([q_xyzw.w, q_xyzw.x, q_xyzw.y, q_xyzw.z]))
    return mat.reshape(3, 3)


def _world(tf, pose) -> tuple[np.ndarray, np.ndarray]:
    """World position and rotation of a primitive pose in the frame of transform ``tf``."""
    rb = _quat_mat(tf.rotation)
    tb = np.array([tf.translation.x, tf.translation.y, tf.translation.z])
    p = np.array([pose.position.x, pose.position.y, pose.position.z])
    return tb + rb @ p, rb @ _quat_mat(pose.orientation)


def test_foxglove_scene_and_joint_states_decode_with_the_official_schemas(tmp_path):
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    m, log, gpos, gmat = fox_trial()
    n = log.n_ticks
    path = write_trial_log(tmp_path / "fox.mcap", log, model=m)
    msgs, schemas = _foxglove_messages(path)
    assert {t: s.name for t, s in schemas.items() if s.name.startswith("foxglove.")} == {
        "/tf": "foxglove.FrameTransforms", "/scene/robot": "foxglove.SceneUpdate",
        "/scene/balance": "foxglove.SceneUpdate", "/joint_states": "foxglove.JointStates"}
    # the schema is the official descriptor, byte for byte
    fds = descriptor_pb2.FileDescriptorSet.FromString(schemas["/scene/robot"].data)
    official = descriptor_pb2.FileDescriptorProto()
    SceneUpdate.DESCRIPTOR.file.CopyToProto(official)
    assert fds.file[-1] == official
    assert len(msgs["/scene/robot"]) == 1 and len(msgs["/scene/balance"]) == n == len(msgs["/joint_states"])

    # Robot: one frame-locked entity per geom in its body frame; composed with /tf of any
    # tick, every primitive sits where MuJoCo puts the geom.
    (scene,) = msgs["/scene/robot"]
    by_id = {e.id: e for e in scene.entities}
    assert len(by_id) == m.ngeom
    import mujoco

    for k in (0, 17, n - 1):
        tfs = {tf.child_frame_id: tf for tf in msgs["/tf"][k].transforms}
        for g in range(m.ngeom):
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
            gname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
            if m.geom_bodyid[g] == 0:
                assert by_id[f"robot/world/{gname}"].frame_id == "world"
                continue
            e = by_id[f"robot/{body}/{gname}"]
            assert e.frame_id == body and e.frame_locked
            prims = [*e.cubes, *e.cylinders, *e.triangles] or [*e.spheres]
            p, r = _world(tfs[body], prims[0].pose)
            np.testing.assert_allclose(p, gpos[k, g], atol=1e-9)
            np.testing.assert_allclose(r, gmat[k, g], atol=1e-9)
        # the mesh: its world vertices are the tetrahedron of the MJCF, posed by the arm
        hand = by_id["robot/arm/hand"].triangles[0]
        p, r = _world(tfs["arm"], hand.pose)
        got = np.array([[q.x, q.y, q.z] for q in hand.points]) @ r.T + p
        arm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "arm")
        bq = log.body_poses["arm"][1][k]
        bmat = np.empty(9)
        mujoco.mju_quat2Mat(bmat, bq)
        ref = log.body_poses["arm"][0][k] + (TET + [0, 0.05, 0]) @ bmat.reshape(3, 3).T
        np.testing.assert_allclose(np.sort(got, axis=0), np.sort(ref, axis=0), atol=1e-6)
        assert arm > 0
    hand = by_id["robot/arm/hand"].triangles[0]
    assert len(hand.indices) == 3 * m.mesh_facenum[0] and max(hand.indices) == 3
    cap = by_id["robot/base/cap"]
    assert len(cap.cylinders) == 1 and len(cap.spheres) == 2  # a capsule: cylinder + 2 caps
    assert cap.cylinders[0].size.z == pytest.approx(0.2) and cap.spheres[0].size.x == pytest.approx(0.06)
    egg = by_id["robot/fore/egg"].spheres[0]
    assert [egg.size.x, egg.size.y, egg.size.z] == pytest.approx([0.06, 0.04, 0.02])
    assert [egg.color.r, egg.color.g, egg.color.b, egg.color.a] == [0, 0, 1, 1]

    # Balance markers every tick in the world frame.
    ch = log.channels
    for k in (0, 12, n - 1):
        update = msgs["/scene/balance"][k]
        ents = {e.id: e for e in update.entities}
        assert set(ents) == {"com", "icp", "icp_ref", "cop_measured", "support_polygon", "pendulum", "push"}
        assert all(e.frame_id == "world" for e in update.entities)
        assert ents["com"].timestamp.ToNanoseconds() == round(log.time_s[k] * 1e9)
        c = ents["com"].spheres[0].pose.position
        assert [c.x, c.y, c.z] == list(ch["/com"]["position"][k])
        i = ents["icp_ref"].spheres[0].pose.position
        assert [i.x, i.y] == list(ch["/icp"]["reference"][k])
        line = ents["support_polygon"].lines[0]
        np.testing.assert_array_equal([[q.x, q.y] for q in line.points], ch["/polygon"]["vertices"][k])
        arrows = ents["push"].arrows
        if np.any(ch["/push"]["force"][k]):
            (a,) = arrows
            tip, r = _world_arrow(a)
            np.testing.assert_allclose(tip, ch["/push"]["point"][k], atol=1e-12)
            direction = ch["/push"]["force"][k] / np.linalg.norm(ch["/push"]["force"][k])
            np.testing.assert_allclose(r[:, 0], direction, atol=1e-12)
        else:
            assert len(arrows) == 0

    # Joint states: the ROS convention, from qpos/qvel and the applied torques.
    for k in (0, n - 1):
        js = msgs["/joint_states"][k]
        assert [j.name for j in js.joints] == ["shoulder", "elbow"]
        for c, j in enumerate(js.joints):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)
            assert j.position == ch["/state"]["qpos"][k, m.jnt_qposadr[jid]]
            assert j.velocity == ch["/state"]["qvel"][k, m.jnt_dofadr[jid]]
            assert j.effort == ch["/torque"]["applied"][k, c]


def _world_arrow(a) -> tuple[np.ndarray, np.ndarray]:
    r = _quat_mat(a.pose.orientation)
    start = np.array([a.pose.position.x, a.pose.position.y, a.pose.position.z])
    return start + r[:, 0] * (a.shaft_length + a.head_length), r


def test_geometry_attachment_round_trips_and_reader_skips_the_foxglove_view(tmp_path):
    from vhip_wbc.recording.geometry import GEOMETRY_ATTACHMENT, RobotGeometry

    m, log, _, _ = fox_trial(n=30)
    back = read_trial_log(write_trial_log(tmp_path / "fox.mcap", log, model=m))
    assert_logs_equal(log, back)  # the derived Foxglove channels are not read back as topics
    geo = back.geometry()
    assert list(back.attachments) == [GEOMETRY_ATTACHMENT]
    ref = RobotGeometry.from_model(m)
    assert geo.digest() == ref.digest()
    verts, faces = geo.mesh(0)
    np.testing.assert_array_equal(verts, m.mesh_vert.reshape(-1, 3))
    assert faces.shape == (m.mesh_facenum[0], 3)
    # without a model the writer compiles the MJCF of the metadata: the same geometry
    again = read_trial_log(write_trial_log(tmp_path / "fox2.mcap", log))
    assert again.geometry().digest() == ref.digest()
    # a corrupt attachment is a ValueError for the caller to report
    with pytest.raises(ValueError, match="unreadable robot geometry"):
        RobotGeometry.from_bytes(b"PK\x03\x04 not a zip")


def _corrupt(data: bytes, how: str) -> bytes:
    import io
    import struct

    from mcap.reader import make_reader as mr

    chunk = mr(io.BytesIO(data)).get_summary().chunk_indexes[0]
    payload = chunk.chunk_start_offset + chunk.chunk_length - chunk.compressed_size
    out = bytearray(data)
    if how == "zstd_header":
        out[payload + 4 : payload + 20] = bytes(b ^ 0x5A for b in out[payload + 4 : payload + 20])
    elif how == "payload":
        out[payload + 300 : payload + 316] = bytes(b ^ 0x5A for b in out[payload + 300 : payload + 316])
    elif how == "overflow":  # the chunk's uncompressed_size field
        struct.pack_into("<Q", out, chunk.chunk_start_offset + 1 + 8 + 16, 2**63 + 5)
    return bytes(out)


@pytest.mark.parametrize("how, why", [("zstd_header", "ZstdError"), ("payload", "CRC mismatch"),
                                      ("overflow", "OverflowError")])
def test_corrupt_chunks_are_log_file_errors(tmp_path, how, why):
    path = write_trial_log(tmp_path / "trial.mcap", make_log(n=400))
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(_corrupt(path.read_bytes(), how))
    with pytest.raises(LogFileError, match=f"corrupt MCAP data \\(.*{why}") as info:
        read_trial_log(bad)
    assert str(bad) in str(info.value) and "\n" not in str(info.value)


def test_temporary_names_are_unique_and_a_stale_one_is_left_alone(tmp_path):
    stale = tmp_path / "trial.mcap.tmp"
    stale.write_bytes(b"another writer's file")
    path = write_trial_log(tmp_path / "trial.mcap", make_log(n=10))
    assert stale.read_bytes() == b"another writer's file"
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.mcap", "trial.mcap.tmp"]


def test_a_log_without_message_indexes_reads_through_the_generic_reader(tmp_path):
    from mcap.writer import IndexType

    m, log, _, _ = fox_trial(n=50)
    path = write_trial_log(tmp_path / "fox.mcap", log, model=m)
    plain = tmp_path / "plain.mcap"
    with open(path, "rb") as f, open(plain, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(out, index_types=IndexType.CHUNK | IndexType.ATTACHMENT | IndexType.METADATA, chunk_size=4096)
        w.start(library="another writer")
        for s in summary.schemas.values():
            w.register_schema(s.name, s.encoding, s.data)  # ids come out in the same order
        for c in summary.channels.values():
            w.register_channel(c.topic, c.message_encoding, c.schema_id, c.metadata)
        for _, channel, message in reader.iter_messages():
            w.add_message(channel.id, message.log_time, message.data, message.publish_time, message.sequence)
        for a in reader.iter_attachments():
            w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for md in reader.iter_metadata():
            w.add_metadata(md.name, md.metadata)
        w.finish()
    with open(plain, "rb") as f:
        assert all(not c.message_index_offsets for c in make_reader(f).get_summary().chunk_indexes)
    back = read_trial_log(plain)
    assert_logs_equal(log, back)
    assert back.geometry().digest() == read_trial_log(path).geometry().digest()
