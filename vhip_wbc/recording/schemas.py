"""Protobuf schemas of the trial log, built at run time, and their columnar wire encoding.

No ``protoc``: every schema is a ``FileDescriptorProto`` assembled with
``google.protobuf.descriptor_pb2`` and shipped as a serialized ``FileDescriptorSet``
(the MCAP "protobuf" schema encoding: the set holds the file and all its dependencies,
the schema name is the fully qualified message name).

Two kinds of message:

* **Channel messages** (one type per topic, package ``vhip_wbc.log``). Field 1 is
  ``google.protobuf.Timestamp timestamp`` (sim time, the foxglove convention), field 2
  ``double time_s`` (the exact float sim time, since nanoseconds round it), then one
  field per data column, numbered from 3 in the order given. A column whose rows are
  scalars becomes ``double`` (floats) or ``sfixed64`` (integers and booleans); a column
  whose rows are arrays becomes ``repeated double`` / ``repeated sfixed64`` (packed),
  the row flattened in C order (its shape is kept in the channel metadata). Vectors are
  repeated fields rather than x/y/z sub-messages: one rule for every width (qpos 37,
  contact forces 8×3, CoM 3), and Rerun turns a repeated double into one list column.
  Integers use ``sfixed64`` (8 bytes, fixed width) instead of varint ``int64``, so a
  column's bytes are the same width on every row and a whole column encodes with one
  numpy operation.
* **Body poses**: ``foxglove.FrameTransforms`` (FrameTransforms { repeated
  FrameTransform transforms = 1 }, FrameTransform { Timestamp timestamp = 1; string
  parent_frame_id = 2; string child_frame_id = 3; Vector3 translation = 4; Quaternion
  rotation = 5 }, Vector3 {x, y, z}, Quaternion {x, y, z, w}), so Foxglove and Rerun see
  a 3D pose per body.

Encoding is columnar: :class:`RowBytes` builds the serialized bytes of all N messages of
a topic at once as a byte matrix (fixed-width pieces) plus per-row lengths for the
variable-width pieces (varints), then packs the rows with one boolean-mask gather.
Field order on the wire is free in protobuf; the writer puts ``timestamp`` last.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from google.protobuf import descriptor_pb2, timestamp_pb2

__all__ = [
    "FRAME_TRANSFORMS_SCHEMA",
    "LOG_PACKAGE",
    "FieldSpec",
    "RowBytes",
    "channel_schema",
    "encode_channel_messages",
    "encode_frame_transforms",
    "frame_transforms_schema",
    "message_name_for_topic",
]

LOG_PACKAGE = "vhip_wbc.log"
FRAME_TRANSFORMS_SCHEMA = "foxglove.FrameTransforms"
TIMESTAMP_FIELD = "timestamp"
TIME_FIELD = "time_s"
RESERVED_FIELDS = (TIMESTAMP_FIELD, TIME_FIELD)
FIRST_DATA_FIELD_NUMBER = 3
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_FDP = descriptor_pb2.FieldDescriptorProto

WIRE_I64 = 1  # double, sfixed64
WIRE_LEN = 2  # strings, sub-messages, packed repeated


@dataclass(frozen=True)
class FieldSpec:
    """One data column of a channel.

    name: protobuf field name (an identifier); number: field number;
    is_int: stored as sfixed64 (else double); shape: the row shape, () for a scalar;
    dtype: the numpy dtype name to restore on reading (e.g. "float64", "int32", "bool").
    """

    name: str
    number: int
    is_int: bool
    shape: tuple[int, ...]
    dtype: str

    @property
    def repeated(self) -> bool:
        return self.shape != ()

    @property
    def width(self) -> int:
        """Number of 8-byte values per row."""
        return int(np.prod(self.shape, dtype=np.int64)) if self.shape else 1


def check_field_name(name: str) -> None:
    """Raise ValueError if ``name`` cannot be a protobuf field of a channel message."""
    if not isinstance(name, str) or not _IDENT.match(name):
        raise ValueError(f"field name {name!r} is not an identifier [A-Za-z_][A-Za-z0-9_]*")
    if name in RESERVED_FIELDS:
        raise ValueError(f"field name {name!r} is reserved ({', '.join(RESERVED_FIELDS)})")


def message_name_for_topic(topic: str) -> str:
    """CamelCase message name for a topic: ``"/qp/status"`` → ``"QpStatus"``."""
    words = [w for w in re.split(r"[^A-Za-z0-9]+", topic) if w]
    name = "".join(w[:1].upper() + w[1:] for w in words) or "Topic"
    return name if name[0].isalpha() else "T" + name


def _timestamp_file() -> descriptor_pb2.FileDescriptorProto:
    fdp = descriptor_pb2.FileDescriptorProto()
    timestamp_pb2.DESCRIPTOR.CopyToProto(fdp)
    return fdp


def _add_field(msg, name: str, number: int, ftype: int, label: int = 1, type_name: str = ""):
    f = msg.field.add()
    f.name = name
    f.number = number
    f.type = ftype
    f.label = label
    if type_name:
        f.type_name = type_name
    return f


def channel_schema(message_name: str, specs: list[FieldSpec]) -> bytes:
    """Serialized FileDescriptorSet for one channel message ``vhip_wbc.log.<message_name>``."""
    fdp = descriptor_pb2.FileDescriptorProto()
    fdp.name = f"vhip_wbc/log/{message_name}.proto"
    fdp.package = LOG_PACKAGE
    fdp.syntax = "proto3"
    fdp.dependency.append("google/protobuf/timestamp.proto")
    msg = fdp.message_type.add()
    msg.name = message_name
    _add_field(msg, TIMESTAMP_FIELD, 1, _FDP.TYPE_MESSAGE, type_name=".google.protobuf.Timestamp")
    _add_field(msg, TIME_FIELD, 2, _FDP.TYPE_DOUBLE)
    for s in specs:
        _add_field(
            msg,
            s.name,
            s.number,
            _FDP.TYPE_SFIXED64 if s.is_int else _FDP.TYPE_DOUBLE,
            _FDP.LABEL_REPEATED if s.repeated else _FDP.LABEL_OPTIONAL,
        )
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.append(_timestamp_file())
    fds.file.append(fdp)
    return fds.SerializeToString()


def frame_transforms_schema() -> bytes:
    """Serialized FileDescriptorSet of ``foxglove.FrameTransforms`` and its dependencies."""
    files = []
    for name, fields in (("Vector3", "xyz"), ("Quaternion", "xyzw")):
        fdp = descriptor_pb2.FileDescriptorProto()
        fdp.name = f"foxglove/{name}.proto"
        fdp.package = "foxglove"
        fdp.syntax = "proto3"
        msg = fdp.message_type.add()
        msg.name = name
        for i, c in enumerate(fields, start=1):
            _add_field(msg, c, i, _FDP.TYPE_DOUBLE)
        files.append(fdp)

    ft = descriptor_pb2.FileDescriptorProto()
    ft.name = "foxglove/FrameTransform.proto"
    ft.package = "foxglove"
    ft.syntax = "proto3"
    ft.dependency.extend(["foxglove/Quaternion.proto", "foxglove/Vector3.proto", "google/protobuf/timestamp.proto"])
    msg = ft.message_type.add()
    msg.name = "FrameTransform"
    _add_field(msg, "timestamp", 1, _FDP.TYPE_MESSAGE, type_name=".google.protobuf.Timestamp")
    _add_field(msg, "parent_frame_id", 2, _FDP.TYPE_STRING)
    _add_field(msg, "child_frame_id", 3, _FDP.TYPE_STRING)
    _add_field(msg, "translation", 4, _FDP.TYPE_MESSAGE, type_name=".foxglove.Vector3")
    _add_field(msg, "rotation", 5, _FDP.TYPE_MESSAGE, type_name=".foxglove.Quaternion")

    fts = descriptor_pb2.FileDescriptorProto()
    fts.name = "foxglove/FrameTransforms.proto"
    fts.package = "foxglove"
    fts.syntax = "proto3"
    fts.dependency.append("foxglove/FrameTransform.proto")
    msg = fts.message_type.add()
    msg.name = "FrameTransforms"
    _add_field(
        msg,
        "transforms",
        1,
        _FDP.TYPE_MESSAGE,
        _FDP.LABEL_REPEATED,
        type_name=".foxglove.FrameTransform",
    )

    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.extend([_timestamp_file(), *files, ft, fts])
    return fds.SerializeToString()


# --------------------------------------------------------------------------------------
# Columnar wire encoding


def varint_bytes(value: int) -> bytes:
    """Protobuf base-128 varint of a non-negative int."""
    out = bytearray()
    while True:
        b = value & 0x7F
        value >>= 7
        if value:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def tag_bytes(number: int, wire_type: int) -> bytes:
    return varint_bytes((number << 3) | wire_type)


_SHIFTS = np.arange(10, dtype=np.uint64) * np.uint64(7)


def varint_columns(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Varints of ``values`` (N,) as a byte matrix (N, w) and the byte count of each row."""
    v = np.asarray(values).astype(np.uint64)  # negative int64 → two's complement, 10 bytes
    groups = (v[:, None] >> _SHIFTS) & np.uint64(0x7F)
    nonzero = groups != 0
    lens = np.where(nonzero.any(axis=1), 10 - np.argmax(nonzero[:, ::-1], axis=1), 1)
    width = int(lens.max()) if len(lens) else 1
    cont = np.arange(width) < (lens - 1)[:, None]
    out = (groups[:, :width] | (cont.astype(np.uint64) << np.uint64(7))).astype(np.uint8)
    return out, lens.astype(np.int64)


class RowBytes:
    """The serialized bytes of N messages, built column by column.

    Pieces are (N, w) uint8 matrices; a piece with per-row lengths uses only its first
    ``lens[i]`` bytes on row i (varints). :meth:`pack` concatenates the rows.
    """

    def __init__(self, n: int):
        self.n = n
        self._pieces: list[tuple[np.ndarray, np.ndarray | None]] = []

    def const(self, data: bytes) -> RowBytes:
        if data:
            row = np.frombuffer(data, dtype=np.uint8)
            self._pieces.append((np.broadcast_to(row, (self.n, len(row))), None))
        return self

    def raw(self, matrix: np.ndarray) -> RowBytes:
        """Append a fixed-width (N, w) uint8 piece."""
        self._pieces.append((matrix, None))
        return self

    def varint(self, values: np.ndarray) -> RowBytes:
        values = np.asarray(values)
        if values.size and values.min() >= 0 and values.max() < 0x80:  # one byte each
            self._pieces.append((values.astype(np.uint8)[:, None], None))
        else:
            self._pieces.append(varint_columns(values))
        return self

    def compact(self) -> RowBytes:
        """Merge the pieces into one (N, w) piece (cheaper to reuse many times)."""
        if len(self._pieces) > 1:
            matrix = np.concatenate([m for m, _ in self._pieces], axis=1)
            if all(lens is None for _, lens in self._pieces):
                self._pieces = [(matrix, None)]
            else:
                data, offsets = self.pack()
                lens = np.diff(offsets)
                width = int(lens.max()) if self.n else 0
                out = np.zeros((self.n, width), dtype=np.uint8)
                out[np.arange(width) < lens[:, None]] = np.frombuffer(data, dtype=np.uint8)
                self._pieces = [(out, lens)]
        return self

    def fixed64(self, number: int, values: np.ndarray, packed: bool) -> RowBytes:
        """Field ``number`` holding ``values`` (N, k) as little-endian 8-byte words.

        ``values`` must already be float64 or int64; ``packed`` gives a packed repeated
        field (tag, byte length, k words), else a scalar (tag, one word; k must be 1).
        """
        values = np.ascontiguousarray(values)
        data = values.view(np.uint8).reshape(self.n, 8 * values.shape[1])
        if packed:
            self.const(tag_bytes(number, WIRE_LEN) + varint_bytes(data.shape[1]))
        else:
            self.const(tag_bytes(number, WIRE_I64))
        return self.raw(data)

    def lengths(self) -> np.ndarray:
        total = np.zeros(self.n, dtype=np.int64)
        for matrix, lens in self._pieces:
            total += matrix.shape[1] if lens is None else lens
        return total

    def message(self, number: int, content: RowBytes) -> RowBytes:
        """Append ``content`` as the sub-message field ``number`` (tag, length, bytes)."""
        self.const(tag_bytes(number, WIRE_LEN))
        self.varint(content.lengths())
        self._pieces.extend(content._pieces)
        return self

    def pack(self) -> tuple[bytes, np.ndarray]:
        """All rows' bytes, concatenated, and the (N + 1,) row offsets into them."""
        if not self._pieces:
            return b"", np.zeros(self.n + 1, dtype=np.int64)
        matrix = np.concatenate([m for m, _ in self._pieces], axis=1)
        if all(lens is None for _, lens in self._pieces):
            offsets = np.arange(self.n + 1, dtype=np.int64) * matrix.shape[1]
            return matrix.tobytes(), offsets
        masks = [
            np.ones(m.shape, dtype=bool) if lens is None else np.arange(m.shape[1]) < lens[:, None]
            for m, lens in self._pieces
        ]
        mask = np.concatenate(masks, axis=1)
        offsets = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(mask.sum(axis=1), out=offsets[1:])
        return matrix[mask].tobytes(), offsets


def _timestamp_content(time_ns: np.ndarray) -> RowBytes:
    """google.protobuf.Timestamp {seconds = 1, nanos = 2} of each row."""
    rows = RowBytes(len(time_ns))
    rows.const(tag_bytes(1, 0)).varint(time_ns // 1_000_000_000)
    rows.const(tag_bytes(2, 0)).varint(time_ns % 1_000_000_000)
    return rows


def encode_channel_messages(
    time_s: np.ndarray, time_ns: np.ndarray, specs: list[FieldSpec], columns: list[np.ndarray]
) -> tuple[bytes, np.ndarray]:
    """Serialized channel messages for all N ticks: (bytes, (N + 1,) offsets).

    ``columns[i]`` is the (N, width) float64 or int64 matrix of ``specs[i]``.
    """
    rows = RowBytes(len(time_s))
    for spec, col in zip(specs, columns, strict=True):
        rows.fixed64(spec.number, col, packed=spec.repeated)
    rows.fixed64(2, time_s.astype(np.float64)[:, None], packed=False)
    rows.message(1, _timestamp_content(time_ns))
    return rows.pack()


def encode_frame_transforms(
    time_ns: np.ndarray,
    names: list[str],
    pos_m: np.ndarray,
    quat_wxyz: np.ndarray,
    parent_frame: str = "world",
) -> tuple[bytes, np.ndarray]:
    """Serialized foxglove.FrameTransforms for all N ticks, one transform per body.

    pos_m: (N, B, 3) positions in the parent frame [m]; quat_wxyz: (N, B, 4) unit
    quaternions w, x, y, z (MuJoCo order), written as foxglove's x, y, z, w.
    """
    n, nb = pos_m.shape[:2]
    vec = np.empty((n, nb, 3, 9), dtype=np.uint8)
    vec[..., 0] = [0x09, 0x11, 0x19]  # tags of fields 1..3, wire type 1
    vec[..., 1:] = np.ascontiguousarray(pos_m, dtype="<f8").view(np.uint8).reshape(n, nb, 3, 8)
    quat = np.empty((n, nb, 4, 9), dtype=np.uint8)
    quat[..., 0] = [0x09, 0x11, 0x19, 0x21]
    xyzw = np.ascontiguousarray(np.asarray(quat_wxyz, dtype="<f8")[..., [1, 2, 3, 0]])
    quat[..., 1:] = xyzw.view(np.uint8).reshape(n, nb, 4, 8)

    stamp = RowBytes(n).message(1, _timestamp_content(time_ns)).compact()
    parent = parent_frame.encode()
    head_vec = tag_bytes(4, WIRE_LEN) + varint_bytes(27)
    head_quat = tag_bytes(5, WIRE_LEN) + varint_bytes(36)
    rows = RowBytes(n)
    for b, name in enumerate(names):
        child = name.encode()
        transform = RowBytes(n)
        transform.const(
            tag_bytes(2, WIRE_LEN)
            + varint_bytes(len(parent))
            + parent
            + tag_bytes(3, WIRE_LEN)
            + varint_bytes(len(child))
            + child
            + head_vec
        )
        transform.raw(vec[:, b].reshape(n, 27))
        transform.const(head_quat)
        transform.raw(quat[:, b].reshape(n, 36))
        transform._pieces.extend(stamp._pieces)
        rows.message(1, transform)
    return rows.pack()
