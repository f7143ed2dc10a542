import json

import pytest

from vhip_wbc.exceptions import SearchInputError
from vhip_wbc.search.store import TrialRecord, TrialStore, read_records


def rec(i: float) -> TrialRecord:
    return TrialRecord(direction_deg=90.0, controller="default", normalized_impulse=i,
                       recovered=i < 0.3, result={"recovered": i < 0.3, "wall_s": 1.0})


def test_append_read_and_cut_tail(tmp_path):
    path = tmp_path / "trials.jsonl"
    with TrialStore(path) as s:
        s.append(rec(0.5))
        s.append(rec(0.25))
    # a kill in the middle of a write leaves an unterminated line
    with open(path, "ab") as f:
        f.write(b'{"format": "vhip_wbc.search.trial/1", "direction_')
    got = read_records(path)
    assert [r.normalized_impulse for r in got] == [0.5, 0.25]
    with TrialStore(path) as s:  # reopening drops the cut line, then appends
        s.append(rec(0.375))
    lines = path.read_text().splitlines()
    assert len(lines) == 3 and all(json.loads(x)["format"] for x in lines)
    assert [r.key for r in read_records(path)][2] == (90.0, "default", 0.375)


def test_foreign_line_is_an_error(tmp_path):
    path = tmp_path / "trials.jsonl"
    path.write_text('{"hello": 1}\n')
    with pytest.raises(SearchInputError, match="line 1 is not a trial record"):
        read_records(path)
