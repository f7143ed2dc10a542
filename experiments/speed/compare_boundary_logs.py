"""Compare two search output folders' kept boundary logs, message by message (speed §11).

    python experiments/speed/compare_boundary_logs.py OUT_A OUT_B

Every ``boundary/**/*.mcap`` of either folder must be in both, with the same channels
(topic, schema name and data, encoding, metadata), the same messages in file order (channel,
sequence, log and publish time, payload bytes), the same attachments (names, media types;
the geometry ``.npz`` compared array by array: its zip entries carry their write time) and
the same metadata records, the trial ``result`` JSON compared without ``wall_s`` and
``mcap`` (a wall time, and a path inside the folder). ``/qp`` messages are compared field
by field without ``solve_time`` (the QP's wall time: it differs between any two runs).
The folders' ``trials.jsonl`` must hold the same trials with the same results (again without ``wall_s`` and ``mcap``).
Exit status 0 if everything matches.
"""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

VOLATILE = ("wall_s", "mcap")
#: per-tick fields that are wall times, not results: cleared before comparing
VOLATILE_FIELDS = {"/qp": ("solve_time",)}


def _stripper(schema, fields: tuple[str, ...]):
    pool = descriptor_pool.DescriptorPool()
    for fdp in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fdp)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))

    def strip(data: bytes) -> bytes:
        msg = cls.FromString(data)
        for name in fields:
            if name in cls.DESCRIPTOR.fields_by_name:
                msg.ClearField(name)
        return msg.SerializeToString(deterministic=True)

    return strip


def _result(text: str) -> dict:
    return {k: v for k, v in json.loads(text).items() if k not in VOLATILE}


def _summary(path: Path) -> dict:
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels, strip = {}, {}
        for cid, ch in summary.channels.items():
            sc = summary.schemas[ch.schema_id]
            channels[cid] = (ch.topic, ch.message_encoding, dict(ch.metadata), sc.name, sc.encoding, bytes(sc.data))
            if ch.topic in VOLATILE_FIELDS:
                strip[cid] = _stripper(sc, VOLATILE_FIELDS[ch.topic])
        messages = [(channels[ch.id][0], m.sequence, m.log_time, m.publish_time,
                     strip[ch.id](m.data) if ch.id in strip else bytes(m.data))
                    for _, ch, m in reader.iter_messages(log_time_order=False)]
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        atts = {a.name: (a.media_type, a.log_time, bytes(a.data)) for a in reader.iter_attachments()}
    if "vhip_wbc" in meta and "result" in meta["vhip_wbc"]:
        meta["vhip_wbc"]["result"] = _result(meta["vhip_wbc"]["result"])
    return {"channels": sorted(channels.values()), "messages": messages, "metadata": meta, "attachments": atts}


def _npz_equal(a: bytes, b: bytes) -> bool:
    with np.load(io.BytesIO(a), allow_pickle=False) as za, np.load(io.BytesIO(b), allow_pickle=False) as zb:
        return za.files == zb.files and all(np.array_equal(za[k], zb[k]) for k in za.files)


def compare_log(a: Path, b: Path) -> list[str]:
    sa, sb = _summary(a), _summary(b)
    bad = []
    if sa["channels"] != sb["channels"]:
        bad.append("channels differ")
    if len(sa["messages"]) != len(sb["messages"]):
        bad.append(f"{len(sa['messages'])} vs {len(sb['messages'])} messages")
    else:
        diff = sum(x != y for x, y in zip(sa["messages"], sb["messages"], strict=True))
        if diff:
            bad.append(f"{diff} messages differ")
    if sa["metadata"] != sb["metadata"]:
        bad.append("metadata differ")
    ta, tb = sa["attachments"], sb["attachments"]
    if sorted(ta) != sorted(tb):
        bad.append("attachment names differ")
    else:
        for name in ta:
            (ma, la, da), (mb, lb, db) = ta[name], tb[name]
            same = da == db or (name.endswith(".npz") and _npz_equal(da, db))
            if ma != mb or la != lb or not same:
                bad.append(f"attachment {name} differs")
    return bad


def _trials(out: Path) -> dict:
    recs = {}
    for line in (out / "trials.jsonl").read_text().splitlines():
        r = json.loads(line)
        if "result" not in r:
            continue
        key = (r["direction_deg"], r["controller"], r["normalized_impulse"])
        recs[key] = (r["recovered"], {k: v for k, v in r["result"].items() if k not in VOLATILE})
    return recs


def main(argv: list[str]) -> int:
    a, b = Path(argv[0]), Path(argv[1])
    la = sorted(p.relative_to(a) for p in (a / "boundary").rglob("*.mcap"))
    lb = sorted(p.relative_to(b) for p in (b / "boundary").rglob("*.mcap"))
    ok = True
    if la != lb:
        print(f"different boundary logs: only in A {sorted(set(la) - set(lb))}, only in B {sorted(set(lb) - set(la))}")
        ok = False
    n_msgs = 0
    for rel in sorted(set(la) & set(lb)):
        bad = compare_log(a / rel, b / rel)
        n_msgs += len(_summary(a / rel)["messages"])
        print(f"{rel}: {'identical messages' if not bad else '; '.join(bad)}")
        ok = ok and not bad
    ta, tb = _trials(a), _trials(b)
    same_trials = ta == tb
    print(f"trials.jsonl: {len(ta)} vs {len(tb)} trials, results {'equal' if same_trials else 'DIFFER'} "
          f"(without {', '.join(VOLATILE)})")
    print(f"{len(la)} boundary logs, {n_msgs} messages compared: {'MATCH' if ok and same_trials else 'MISMATCH'}")
    return 0 if ok and same_trials else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
