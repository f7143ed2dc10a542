import math

import pytest

from vhip_wbc.exceptions import SearchInputError
from vhip_wbc.search.bisection import Bisection, Bracket


def drive(bracket: Bracket, outcome) -> Bisection:
    b = Bisection(bracket)
    while not b.done:
        pending = b.pending()
        assert pending, "a running bisection must ask for something"
        for i in pending:
            b.record(i, outcome(i))
    return b


@pytest.mark.parametrize("thr", [0.0123, 0.271, 0.295, 0.5, 0.999])
def test_converges_within_one_resolution_below_threshold(thr):
    res = 0.005
    b = drive(Bracket(resolution=res, rechecks=0), lambda i: i <= thr)
    o = b.outcome()
    assert o.status == "converged"
    assert thr - res <= o.max_normalized_impulse <= thr
    assert o.min_failed_normalized_impulse > thr
    assert o.min_failed_normalized_impulse - o.max_normalized_impulse <= res
    # first probe at hi, then ceil(log2(1/res)) halvings
    assert o.trials == 1 + math.ceil(math.log2(1.0 / res))
    assert not o.non_monotone


def test_expands_and_caps():
    b = drive(Bracket(resolution=0.01, max_normalized_impulse=0.5, cap_normalized_impulse=1.5,
                      rechecks=0), lambda i: i <= 1.2)
    o = b.outcome()
    seq = [i for i, _ in o.sequence]
    assert seq[:3] == [0.5, 1.0, 1.5]
    assert 1.19 <= o.max_normalized_impulse <= 1.2 and o.status == "converged"
    capped = drive(Bracket(resolution=0.01, max_normalized_impulse=0.5,
                           cap_normalized_impulse=1.5), lambda i: True).outcome()
    assert capped.status == "capped" and capped.max_normalized_impulse == 1.5
    assert capped.min_failed_normalized_impulse is None


def test_verify_lower():
    o = drive(Bracket(resolution=0.01, min_normalized_impulse=0.1, verify_lower=True),
              lambda i: False).outcome()
    assert o.status == "lower_failed" and o.max_normalized_impulse is None and o.trials == 1
    ok = drive(Bracket(resolution=0.01, min_normalized_impulse=0.1, verify_lower=True,
                       rechecks=0), lambda i: i < 0.3).outcome()
    assert ok.sequence[0] == (0.1, True) and 0.29 <= ok.max_normalized_impulse < 0.3


def test_non_monotone_is_reported_not_hidden():
    thr = 0.27

    def outcome(i):  # a band of falls at a third of the threshold
        return i <= thr and not (0.08 <= i <= 0.1)

    plain = drive(Bracket(resolution=0.01, rechecks=0), outcome).outcome()
    assert not plain.non_monotone  # bisection alone cannot see it: hence the re-checks
    o = drive(Bracket(resolution=0.01, rechecks=2), outcome).outcome()
    assert o.non_monotone
    failed_low = [f for f, _ in o.inversions]
    assert failed_low and all(0.08 <= f <= 0.1 for f in failed_low)
    assert all(r > f for f, r in o.inversions)
    assert o.max_normalized_impulse == plain.max_normalized_impulse  # boundary kept
    assert o.trials == plain.trials + 2


def test_sequence_depends_only_on_outcomes():
    br = Bracket(resolution=0.003)
    a = drive(br, lambda i: i <= 0.3).outcome().sequence
    b = drive(br, lambda i: i <= 0.3).outcome().sequence
    assert a == b
    c = drive(br, lambda i: i <= 0.31).outcome().sequence
    assert a != c


def test_record_rejects_unrequested():
    b = Bisection(Bracket(resolution=0.01))
    with pytest.raises(ValueError, match="not requested"):
        b.record(0.123, True)


@pytest.mark.parametrize("kwargs,field", [
    ({"resolution": 0.0}, "resolution"),
    ({"resolution": -0.01}, "resolution"),
    ({"resolution": float("nan")}, "resolution"),
    ({"resolution": 2.0}, "resolution"),
    ({"resolution": 0.01, "max_normalized_impulse": 0.0}, "max_impulse"),
    ({"resolution": 0.01, "min_normalized_impulse": -1.0}, "min_impulse"),
    ({"resolution": 0.01, "cap_normalized_impulse": 0.5}, "impulse_cap"),
    ({"resolution": 0.01, "rechecks": -1}, "rechecks"),
])
def test_bad_bracket(kwargs, field):
    with pytest.raises(SearchInputError, match=f"^{field}: "):
        Bracket(**kwargs)
