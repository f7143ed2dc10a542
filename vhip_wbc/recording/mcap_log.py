"""One MCAP file per trial: every control tick of every channel, body poses, metadata.

The trial loop records into preallocated arrays and hands them over once, as a
:class:`TrialLog`; :func:`write_trial_log` writes the whole file at the end of the trial
and :func:`read_trial_log` gives the arrays back (no per-tick I/O during the trial).

File layout:

* one channel per topic of ``TrialLog.channels``, message encoding ``protobuf``, one
  message per tick, with its own message type ``vhip_wbc.log.<CamelTopic>`` (see
  :mod:`vhip_wbc.recording.schemas` for the field rules); the channel metadata key
  ``vhip_wbc.fields`` holds the JSON list of ``{name, dtype, shape}`` so a reader gets
  back the exact dtype and row shape (e.g. contact forces (N, 8, 3));
* body poses on topic :data:`BODY_POSES_TOPIC` (``/tf``) as ``foxglove.FrameTransforms``,
  one message per tick with one transform per body from ``world``;
* log time = publish time = sim time in ns, sequence = tick index;
* metadata record ``vhip_wbc``: ``TrialLog.metadata`` verbatim (scenario YAML, robot
  MJCF and its SHA-256, package version, result JSON — see :func:`trial_metadata`);
  record ``vhip_wbc.format``: format version, tick count, body names;
* chunks of ~1 MB compressed with zstd (fast level -1: the float payload hardly
  compresses, the framing does), with message indexes and a summary section.

Atomicity: the file is written to ``path.with_suffix(".mcap.tmp")`` in the same folder,
fsynced and renamed over ``path`` with :func:`os.replace`; on any exception the
temporary file is removed and an existing file at ``path`` is left untouched, so a
crash never leaves a truncated log under the final name.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zstandard
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.data_stream import RecordBuilder
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from vhip_wbc import __version__
from vhip_wbc.exceptions import LogFileError
from vhip_wbc.recording.schemas import (
    FIRST_DATA_FIELD_NUMBER,
    FRAME_TRANSFORMS_SCHEMA,
    LOG_PACKAGE,
    TIME_FIELD,
    FieldSpec,
    channel_schema,
    check_field_name,
    encode_channel_messages,
    encode_frame_transforms,
    frame_transforms_schema,
    message_name_for_topic,
)

__all__ = [
    "BODY_POSES_TOPIC",
    "METADATA_NAME",
    "TrialLog",
    "read_trial_log",
    "trial_metadata",
    "write_trial_log",
]

BODY_POSES_TOPIC = "/tf"
METADATA_NAME = "vhip_wbc"
FORMAT_METADATA_NAME = "vhip_wbc.format"
FORMAT_VERSION = "1"
FIELDS_KEY = "vhip_wbc.fields"
WORLD_FRAME = "world"
MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class TrialLog:
    """Everything recorded in one trial, as arrays with one row per control tick.

    time_s: (N,) sim time [s], non-decreasing, ≥ 0.
    channels: topic → field → (N,) or (N, ...) array (float, int or bool); each topic
        becomes one protobuf message type.
    body_poses: body name → (pos (N, 3) [m], quat_wxyz (N, 4)), in the world frame.
    metadata: str → str (e.g. "scenario", "robot_mjcf", "robot_mjcf_sha256",
        "vhip_wbc_version", "result").
    """

    time_s: np.ndarray
    channels: dict[str, dict[str, np.ndarray]]
    body_poses: dict[str, tuple[np.ndarray, np.ndarray]]
    metadata: dict[str, str]

    @property
    def n_ticks(self) -> int:
        return int(len(self.time_s))


def trial_metadata(scenario_yaml: str, robot_mjcf: str, result_json: str | None = None, **extra: str) -> dict[str, str]:
    """The standard metadata of a trial log: scenario, MJCF, its SHA-256, package version."""
    meta = {
        "scenario": scenario_yaml,
        "robot_mjcf": robot_mjcf,
        "robot_mjcf_sha256": hashlib.sha256(robot_mjcf.encode()).hexdigest(),
        "vhip_wbc_version": __version__,
    }
    if result_json is not None:
        meta["result"] = result_json
    meta.update(extra)
    return meta


# --------------------------------------------------------------------------------------
# Writing


def _column(topic: str, name: str, value: object, n: int) -> tuple[np.ndarray, str, bool]:
    """(N, width) float64/int64 matrix of one field, its dtype name and whether it is int."""
    arr = np.asarray(value)
    where = f"channel {topic!r} field {name!r}"
    if arr.ndim == 0 or arr.shape[0] != n:
        raise ValueError(f"{where}: expected {n} rows (one per tick), got shape {arr.shape}")
    kind = arr.dtype.kind
    width = int(np.prod(arr.shape[1:], dtype=np.int64))
    if kind == "f":
        return arr.reshape(n, width).astype("<f8", copy=False), arr.dtype.name, False
    if kind in "ib" or (kind == "u" and arr.dtype.itemsize < 8):
        return arr.reshape(n, width).astype("<i8", copy=False), arr.dtype.name, True
    raise ValueError(f"{where}: unsupported dtype {arr.dtype} (floats, ints < 2^63, bools)")


def _check_log(log: TrialLog) -> np.ndarray:
    time_s = np.asarray(log.time_s, dtype=np.float64)
    if time_s.ndim != 1:
        raise ValueError(f"time_s must be 1-D, got shape {time_s.shape}")
    if not np.all(np.isfinite(time_s)) or (len(time_s) and time_s[0] < 0.0):
        raise ValueError("time_s must be finite and >= 0")
    if np.any(np.diff(time_s) < 0.0):
        raise ValueError("time_s must be non-decreasing")
    if len(time_s) and not log.channels:
        raise ValueError("a trial log needs at least one channel (it carries time_s)")
    if BODY_POSES_TOPIC in log.channels:
        raise ValueError(f"topic {BODY_POSES_TOPIC!r} is reserved for the body poses")
    for key, value in log.metadata.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise ValueError(f"metadata must map str to str, got {key!r}: {type(value).__name__}")
    return time_s


def write_trial_log(path: Path, log: TrialLog) -> Path:
    """Write ``log`` to ``path`` atomically (temporary name, then rename) and return ``path``.

    Raises ValueError for an inconsistent log (wrong row counts, bad names or dtypes);
    nothing is left on disk then, nor on any other failure.
    """
    path = Path(path)
    time_s = _check_log(log)
    n = len(time_s)
    time_ns = np.round(time_s * 1e9).astype(np.int64)

    # Encode everything first: an inconsistent log fails before any file exists.
    encoded = []  # (topic, schema name, schema bytes, channel metadata, bytes, offsets)
    used_names: set[str] = set()
    for topic, fields in log.channels.items():
        if not isinstance(topic, str) or not topic:
            raise ValueError(f"topic must be a non-empty string, got {topic!r}")
        specs: list[FieldSpec] = []
        columns: list[np.ndarray] = []
        for number, (name, value) in enumerate(fields.items(), start=FIRST_DATA_FIELD_NUMBER):
            check_field_name(name)
            col, dtype, is_int = _column(topic, name, value, n)
            shape = tuple(int(s) for s in np.shape(value)[1:])
            specs.append(FieldSpec(name, number, is_int, shape, dtype))
            columns.append(col)
        message_name = message_name_for_topic(topic)
        base, k = message_name, 2
        while message_name in used_names:
            message_name, k = f"{base}{k}", k + 1
        used_names.add(message_name)
        meta = {FIELDS_KEY: json.dumps([{"name": s.name, "dtype": s.dtype, "shape": list(s.shape)} for s in specs])}
        data, offsets = encode_channel_messages(time_s, time_ns, specs, columns)
        encoded.append(
            (
                topic,
                f"{LOG_PACKAGE}.{message_name}",
                channel_schema(message_name, specs),
                meta,
                data,
                offsets,
            )
        )

    bodies = list(log.body_poses)
    if bodies:
        pos = np.empty((n, len(bodies), 3))
        quat = np.empty((n, len(bodies), 4))
        for b, name in enumerate(bodies):
            if not isinstance(name, str) or not name:
                raise ValueError(f"body name must be a non-empty string, got {name!r}")
            p, q = log.body_poses[name]
            if np.shape(p) != (n, 3) or np.shape(q) != (n, 4):
                raise ValueError(
                    f"body {name!r}: expected pos ({n}, 3) and quat_wxyz ({n}, 4), got {np.shape(p)} and {np.shape(q)}"
                )
            pos[:, b] = p
            quat[:, b] = q
        data, offsets = encode_frame_transforms(time_ns, bodies, pos, quat, WORLD_FRAME)
        encoded.append(
            (
                BODY_POSES_TOPIC,
                FRAME_TRANSFORMS_SCHEMA,
                frame_transforms_schema(),
                {"vhip_wbc.bodies": json.dumps(bodies)},
                data,
                offsets,
            )
        )

    tmp = path.with_suffix(".mcap.tmp")
    try:
        with open(tmp, "wb") as stream:
            _write_mcap(
                stream,
                encoded,
                time_ns,
                [
                    (METADATA_NAME, dict(log.metadata)),
                    (
                        FORMAT_METADATA_NAME,
                        {
                            "format_version": FORMAT_VERSION,
                            "ticks": str(n),
                            "bodies": json.dumps(bodies),
                        },
                    ),
                ],
            )
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


# --------------------------------------------------------------------------------------
# MCAP bulk writer
#
# mcap.writer.Writer costs ~4-10 µs of Python per message (32 000 messages for a 4 s
# trial with 16 topics: most of the budget). All messages of a trial are known at once,
# so the Message and MessageIndex records are built here with numpy, chunk by chunk;
# every other record (header, schemas, channels, chunks, chunk/metadata indexes,
# statistics, summary offsets, footer) is serialized by mcap.records, in the layout
# mcap's own Writer uses: schemas and channels in the data section and repeated in the
# summary, zstd chunks of ~1 MB followed by their message indexes, CRCs on chunks and
# on the summary.

CHUNK_SIZE_BYTES = 1 << 20
_MESSAGE_HEADER = np.dtype(
    [
        ("op", "u1"),
        ("len", "<u8"),
        ("channel", "<u2"),
        ("seq", "<u4"),
        ("log", "<u8"),
        ("pub", "<u8"),
    ]
)  # packed: 31 bytes, opcode + record length + the Message record's fixed fields
_INDEX_ENTRY = np.dtype([("log", "<u8"), ("offset", "<u8")])


def _write_mcap(stream, encoded, time_ns: np.ndarray, metadata: list[tuple[str, dict]]) -> None:
    """Write a complete MCAP file; ``encoded`` rows are (topic, schema name, schema
    bytes, channel metadata, message bytes, (N + 1,) offsets)."""
    rb = RecordBuilder()
    stream.write(MCAP_MAGIC)
    Header(profile="", library=f"vhip_wbc {__version__}").write(rb)
    schemas, channels = [], []
    for k, (topic, schema_name, schema_data, meta, _, _) in enumerate(encoded, start=1):
        schemas.append(Schema(id=k, data=schema_data, encoding="protobuf", name=schema_name))
        channels.append(Channel(id=k, topic=topic, message_encoding="protobuf", metadata=meta, schema_id=k))
    for record in (*schemas, *channels):
        record.write(rb)
    stream.write(rb.end())

    n, n_topics = len(time_ns), len(encoded)
    lengths = np.zeros((n, n_topics), dtype=np.int64)
    for j, (*_, offsets) in enumerate(encoded):
        lengths[:, j] = np.diff(offsets)
    record_len = lengths + _MESSAGE_HEADER.itemsize  # whole Message record per message
    tick_bytes = np.cumsum(record_len.sum(axis=1))
    bounds = [0]
    while bounds[-1] < n:  # ticks per chunk, ~CHUNK_SIZE_BYTES uncompressed
        done = tick_bytes[bounds[-1] - 1] if bounds[-1] else 0
        bounds.append(max(int(np.searchsorted(tick_bytes, done + CHUNK_SIZE_BYTES)), bounds[-1] + 1))
        bounds[-1] = min(bounds[-1], n)
    channel_ids = np.arange(1, n_topics + 1, dtype=np.uint16)
    views = [memoryview(data) for *_, data, _ in encoded]
    offs = [offsets.tolist() for *_, offsets in encoded]
    compressor = zstandard.ZstdCompressor(level=-1)
    chunk_indexes = []
    for i0, i1 in zip(bounds[:-1], bounds[1:], strict=True):
        t = i1 - i0
        header = np.empty((t, n_topics), dtype=_MESSAGE_HEADER)
        header["op"] = Opcode.MESSAGE
        header["len"] = lengths[i0:i1] + (_MESSAGE_HEADER.itemsize - 9)
        header["channel"] = channel_ids
        header["seq"] = np.arange(i0, i1)[:, None]
        header["log"] = time_ns[i0:i1, None]
        header["pub"] = time_ns[i0:i1, None]
        hv = memoryview(header.tobytes())
        size = _MESSAGE_HEADER.itemsize
        pieces = []
        append = pieces.append
        k = 0
        for i in range(i0, i1):
            for view, off in zip(views, offs, strict=True):
                append(hv[k : k + size])
                append(view[off[i] : off[i + 1]])
                k += size
        records = b"".join(pieces)
        # Offsets of every message record inside the uncompressed chunk.
        starts = np.zeros(t * n_topics, dtype=np.int64)
        np.cumsum(record_len[i0:i1].ravel()[:-1], out=starts[1:])
        starts = starts.reshape(t, n_topics)

        compressed = compressor.compress(records)
        chunk_start = stream.tell()
        Chunk(
            compression="zstd",
            data=compressed,
            message_start_time=int(time_ns[i0]),
            message_end_time=int(time_ns[i1 - 1]),
            uncompressed_crc=zlib.crc32(records),
            uncompressed_size=len(records),
        ).write(rb)
        chunk_bytes = rb.end()
        stream.write(chunk_bytes)
        index_start = stream.tell()
        index_offsets, parts, pos = {}, [], index_start
        for j in range(n_topics):
            entries = np.empty(t, dtype=_INDEX_ENTRY)
            entries["log"] = time_ns[i0:i1]
            entries["offset"] = starts[:, j]
            body = entries.tobytes()
            head = struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 6 + len(body), j + 1, len(body))
            index_offsets[j + 1] = pos
            parts += [head, body]
            pos += len(head) + len(body)
        stream.write(b"".join(parts))
        chunk_indexes.append(
            ChunkIndex(
                message_start_time=int(time_ns[i0]),
                message_end_time=int(time_ns[i1 - 1]),
                chunk_start_offset=chunk_start,
                chunk_length=len(chunk_bytes),
                message_index_offsets=index_offsets,
                message_index_length=pos - index_start,
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(records),
            )
        )

    metadata_indexes = []
    for name, data in metadata:
        offset = stream.tell()
        Metadata(name=name, metadata=data).write(rb)
        blob = rb.end()
        stream.write(blob)
        metadata_indexes.append(MetadataIndex(offset=offset, length=len(blob), name=name))
    DataEnd(data_section_crc=0).write(rb)
    stream.write(rb.end())

    summary_start = stream.tell()
    statistics = Statistics(
        message_count=n * n_topics,
        schema_count=len(schemas),
        channel_count=len(channels),
        attachment_count=0,
        metadata_count=len(metadata),
        chunk_count=len(chunk_indexes),
        message_start_time=int(time_ns[0]) if n else 0,
        message_end_time=int(time_ns[-1]) if n else 0,
        channel_message_counts={c.id: n for c in channels},
    )
    groups = [
        (Opcode.SCHEMA, schemas),
        (Opcode.CHANNEL, channels),
        (Opcode.STATISTICS, [statistics]),
        (Opcode.CHUNK_INDEX, chunk_indexes),
        (Opcode.METADATA_INDEX, metadata_indexes),
    ]
    offsets_records = []
    for opcode, records in groups:
        group_start = rb.count
        for record in records:
            record.write(rb)
        offsets_records.append(
            SummaryOffset(
                group_opcode=opcode,
                group_start=summary_start + group_start,
                group_length=rb.count - group_start,
            )
        )
    summary_offset_start = summary_start + rb.count
    for record in offsets_records:
        record.write(rb)
    summary = rb.end()
    crc = zlib.crc32(summary)
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start), crc)
    stream.write(summary)
    Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(rb)
    stream.write(rb.end())
    stream.write(MCAP_MAGIC)


# --------------------------------------------------------------------------------------
# Reading


def _message_class(pool: descriptor_pool.DescriptorPool, schema) -> type:
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    for fdp in fds.file:
        try:
            pool.FindFileByName(fdp.name)
        except KeyError:
            pool.Add(fdp)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def _decode_channel(cls: type, datas: list[bytes], field_info: list[dict]) -> dict:
    msgs = [cls.FromString(d) for d in datas]
    n = len(msgs)
    out: dict[str, np.ndarray] = {}
    for info in field_info:
        name, shape, dtype = info["name"], tuple(info["shape"]), np.dtype(info["dtype"])
        if shape == (-1,):  # no channel metadata: rows as the schema gives them
            arr = np.array([list(getattr(m, name)) for m in msgs])
        elif shape:
            width = int(np.prod(shape))
            flat = np.fromiter(
                (x for m in msgs for x in getattr(m, name)),
                dtype=np.int64 if dtype.kind in "iub" else np.float64,
                count=n * width,
            )
            arr = flat.reshape((n, *shape))
        else:
            arr = np.array([getattr(m, name) for m in msgs])
        out[name] = arr.astype(dtype, copy=False)
    out[TIME_FIELD] = np.array([m.time_s for m in msgs], dtype=np.float64)
    return out


def _field_info_from_schema(cls: type) -> list[dict]:
    """Fallback when the channel metadata is missing: shapes from the descriptor."""
    info = []
    for f in cls.DESCRIPTOR.fields:
        if f.number < FIRST_DATA_FIELD_NUMBER:
            continue
        is_int = f.type == f.TYPE_SFIXED64
        repeated = f.label == f.LABEL_REPEATED
        info.append(
            {
                "name": f.name,
                "dtype": "int64" if is_int else "float64",
                "shape": [-1] if repeated else [],
            }
        )
    return info


def read_trial_log(path: Path) -> TrialLog:
    """Read a log written by :func:`write_trial_log` back into arrays.

    Raises :class:`LogFileError` for a missing file, a file that is not MCAP, a
    truncated MCAP (no footer or summary, e.g. a writer killed mid-file) and a foreign
    MCAP (no ``vhip_wbc`` metadata or unknown schemas).
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise LogFileError("no such log file", source=src)
    with open(path, "rb") as stream:
        head = stream.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            raise LogFileError("not an MCAP file (bad magic)", source=src)
        stream.seek(0, os.SEEK_END)
        size = stream.tell()
        stream.seek(max(size - len(MCAP_MAGIC), 0))
        if size < 2 * len(MCAP_MAGIC) or stream.read() != MCAP_MAGIC:
            raise LogFileError("truncated MCAP file (no footer, no summary)", source=src)
        stream.seek(0)
        try:
            reader = make_reader(stream)
            summary = reader.get_summary()
        except (McapError, EOFError, ValueError, KeyError, OSError) as exc:
            raise LogFileError(f"truncated or corrupt MCAP file (summary unreadable: {exc})", source=src) from exc
        if summary is None:
            raise LogFileError("truncated MCAP file (no summary section)", source=src)
        try:
            records = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        except (McapError, EOFError, ValueError, OSError) as exc:
            raise LogFileError(f"corrupt MCAP metadata: {exc}", source=src) from exc
        if METADATA_NAME not in records:
            raise LogFileError(f"foreign MCAP file (no {METADATA_NAME!r} metadata)", source=src)
        fmt = records.get(FORMAT_METADATA_NAME, {})

        pool = descriptor_pool.DescriptorPool()
        classes: dict[int, type] = {}
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            if (
                schema is None
                or schema.encoding != "protobuf"
                or not (schema.name.startswith(LOG_PACKAGE + ".") or schema.name == FRAME_TRANSFORMS_SCHEMA)
            ):
                raise LogFileError(
                    f"foreign MCAP file (channel {channel.topic!r} has schema {getattr(schema, 'name', None)!r})",
                    source=src,
                )
            try:
                classes[cid] = _message_class(pool, schema)
            except Exception as exc:  # malformed descriptor set: not ours
                raise LogFileError(f"unreadable protobuf schema {schema.name!r}: {exc}", source=src) from exc

        datas: dict[int, list[bytes]] = {cid: [] for cid in summary.channels}
        try:
            for _, channel, message in reader.iter_messages(log_time_order=False):
                datas[channel.id].append(message.data)
        except (McapError, EOFError, ValueError, OSError) as exc:
            raise LogFileError(f"corrupt MCAP data: {exc}", source=src) from exc

    try:
        channels: dict[str, dict[str, np.ndarray]] = {}
        body_poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        time_s: np.ndarray | None = None
        for cid, channel in summary.channels.items():
            cls = classes[cid]
            if channel.topic == BODY_POSES_TOPIC:
                body_poses = _decode_body_poses(cls, datas[cid])
                continue
            info_text = channel.metadata.get(FIELDS_KEY)
            info = json.loads(info_text) if info_text else _field_info_from_schema(cls)
            fields = _decode_channel(cls, datas[cid], info)
            t = fields.pop(TIME_FIELD)
            if time_s is None:
                time_s = t
            elif not np.array_equal(t, time_s):
                raise LogFileError(f"channel {channel.topic!r} has other ticks", source=src)
            channels[channel.topic] = fields
    except LogFileError:
        raise
    except Exception as exc:  # undecodable messages
        raise LogFileError(f"undecodable messages: {exc}", source=src) from exc

    if time_s is None:
        time_s = np.zeros(0)
    if not body_poses and len(time_s) == 0:  # an empty trial still names its bodies
        names = json.loads(fmt.get("bodies", "[]"))
        body_poses = {b: (np.zeros((0, 3)), np.zeros((0, 4))) for b in names}
    ticks = fmt.get("ticks")
    if ticks is not None and int(ticks) != len(time_s):
        raise LogFileError(f"expected {ticks} ticks, found {len(time_s)}", source=src)
    return TrialLog(time_s=time_s, channels=channels, body_poses=body_poses, metadata=records[METADATA_NAME])


def _decode_body_poses(cls: type, datas: list[bytes]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    msgs = [cls.FromString(d) for d in datas]
    if not msgs:
        return {}
    names = [tf.child_frame_id for tf in msgs[0].transforms]
    nb, n = len(names), len(msgs)
    values = np.fromiter(
        (
            v
            for m in msgs
            for tf in m.transforms
            for v in (
                tf.translation.x,
                tf.translation.y,
                tf.translation.z,
                tf.rotation.w,
                tf.rotation.x,
                tf.rotation.y,
                tf.rotation.z,
            )
        ),
        dtype=np.float64,
        count=n * nb * 7,
    ).reshape(n, nb, 7)
    return {
        name: (np.ascontiguousarray(values[:, b, :3]), np.ascontiguousarray(values[:, b, 3:]))
        for b, name in enumerate(names)
    }
