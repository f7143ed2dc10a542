"""Warm-started bisection (issue 13): same answers as the plain method on monotone outcomes."""

from __future__ import annotations

import numpy as np
import pytest

from vhip_wbc.search.bisection import Bisection, Bracket


def run(b: Bisection, boundary: float) -> Bisection:
    while not b.done:
        for i in b.pending():
            b.record(i, i <= boundary)
    return b


@pytest.mark.parametrize("bracket", [
    Bracket(resolution=0.01), Bracket(resolution=0.005), Bracket(resolution=0.04, max_normalized_impulse=0.6),
    Bracket(resolution=0.01, min_normalized_impulse=0.1, max_normalized_impulse=0.9),
])
def test_guess_gives_the_plain_answer(bracket: Bracket) -> None:
    rng = np.random.default_rng(3)
    for boundary in np.concatenate([rng.uniform(0.0, 1.3, 300), [0.0, 0.5, 1.0]]):
        plain = run(Bisection(bracket), boundary).outcome()
        for guess in (boundary, boundary + 0.003, boundary - 0.02, boundary + 0.2, 0.0, 0.95, None):
            warm = run(Bisection(bracket, guess=guess), boundary).outcome()
            assert warm.max_normalized_impulse == plain.max_normalized_impulse
            assert warm.min_failed_normalized_impulse == plain.min_failed_normalized_impulse
            assert warm.status == plain.status


def test_a_good_guess_saves_trials() -> None:
    bracket = Bracket(resolution=0.005)
    plain = run(Bisection(bracket), 0.4321).outcome()
    warm = run(Bisection(bracket, guess=plain.max_normalized_impulse), 0.4321)
    assert warm.guessed is True
    assert warm.outcome().trials <= plain.trials - 4


def test_a_wrong_guess_falls_back_and_reuses_its_trials() -> None:
    bracket = Bracket(resolution=0.005)
    plain = run(Bisection(bracket), 0.4321).outcome()
    warm = run(Bisection(bracket, guess=0.2), 0.4321)
    assert warm.guessed is False
    assert warm.outcome().trials <= plain.trials + 2
