"""MCAP trial log: round trip, standard readers, protobuf schemas, atomicity, bad files."""

from __future__ import annotations

import hashlib
import json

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
