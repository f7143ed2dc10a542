"""The append-only record of finished trials: ``trials.jsonl`` in the search's ``--out``.

One JSON object per line, written, flushed and ``fsync``'d as each trial finishes, so a
search killed at any instant loses at most the trials that were still running. The line
of a trial is keyed by ``(direction_deg, controller, normalized_impulse)``; on ``--resume``
the bisections replay these outcomes instead of re-running them.

A kill can cut the last line short. Reading ignores such an unterminated tail, and
:meth:`TrialStore.open_for_append` truncates it (it was never a finished trial) before
appending, so the file stays one valid JSON object per line.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from vhip_wbc.exceptions import SearchInputError
from vhip_wbc.search.bisection import impulse_key

RECORD_FORMAT = "vhip_wbc.search.trial/1"

TrialKey = tuple[float, str, float]


def trial_key(direction_deg: float, controller: str, normalized_impulse: float) -> TrialKey:
    return (round(float(direction_deg), 9), str(controller), impulse_key(normalized_impulse))


@dataclass(frozen=True)
class TrialRecord:
    """One finished trial as stored: the key, the outcome and the trial's result dict."""

    direction_deg: float
    controller: str
    normalized_impulse: float
    recovered: bool
    result: dict

    @property
    def key(self) -> TrialKey:
        return trial_key(self.direction_deg, self.controller, self.normalized_impulse)

    def to_json(self) -> str:
        return json.dumps({
            "format": RECORD_FORMAT,
            "direction_deg": self.direction_deg,
            "controller": self.controller,
            "normalized_impulse": self.normalized_impulse,
            "recovered": self.recovered,
            "result": self.result,
        }, sort_keys=True, default=str)

    @classmethod
    def from_obj(cls, obj: dict) -> TrialRecord:
        return cls(
            direction_deg=float(obj["direction_deg"]),
            controller=str(obj["controller"]),
            normalized_impulse=float(obj["normalized_impulse"]),
            recovered=bool(obj["recovered"]),
            result=dict(obj.get("result") or {}),
        )


def read_records(path: Path) -> list[TrialRecord]:
    """All complete records of ``path`` (none if it does not exist).

    An unterminated last line (a write cut by a kill) is ignored; a corrupt line
    elsewhere is an error, since it means the file is not one of ours.
    """
    if not path.exists():
        return []
    data = path.read_bytes()
    lines = data.split(b"\n")
    complete = lines[:-1]  # the piece after the last newline is unterminated (or empty)
    out: list[TrialRecord] = []
    for number, raw in enumerate(complete, start=1):
        if not raw.strip():
            continue
        try:
            obj = json.loads(raw)
            if obj.get("format") != RECORD_FORMAT:
                raise ValueError(f"format {obj.get('format')!r}")
            out.append(TrialRecord.from_obj(obj))
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise SearchInputError(f"line {number} is not a trial record ({exc})",
                                   source=str(path)) from None
    return out


class TrialStore:
    """Appends :class:`TrialRecord` lines to ``path`` durably (flush + fsync per line)."""

    def __init__(self, path: Path):
        self.path = path
        self._file = None

    def open_for_append(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            data = self.path.read_bytes()
            cut = data.rfind(b"\n") + 1
            if cut != len(data):  # drop an unterminated tail left by a kill
                with open(self.path, "r+b") as f:
                    f.truncate(cut)
                    f.flush()
                    os.fsync(f.fileno())
        self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115

    def append(self, record: TrialRecord) -> None:
        if self._file is None:
            raise RuntimeError("store not open")
        self._file.write(record.to_json() + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> TrialStore:
        self.open_for_append()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def index_records(records: list[TrialRecord]) -> dict[TrialKey, TrialRecord]:
    """Records by key; the first of duplicates wins (duplicates never arise from a search)."""
    out: dict[TrialKey, TrialRecord] = {}
    for record in records:
        out.setdefault(record.key, record)
    return out


def iter_lines(path: Path) -> Iterator[str]:
    """The raw complete lines of ``path`` (for tests and inspection)."""
    if path.exists():
        yield from path.read_text(encoding="utf-8").splitlines()
