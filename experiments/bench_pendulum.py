"""Benchmark of the pendulum library: medians of many calls (µs / ms), one core.

    python experiments/bench_pendulum.py

Measures one force-constrained capture position after the precompute (target ≤ 20 µs),
the precompute itself, the thesis-style integration + search, one Algorithm 1 call
(target ≤ 0.05 ms; the thesis's Java: 0.51 ms with N = 30) and regenerating Fig. 3-4.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from vhip_wbc.pendulum import bangbang, orbital_energy

sys.path.insert(0, str(Path(__file__).resolve().parent / "theory"))


def median_seconds(fn, number: int, repeat: int) -> float:
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - start) / number)
    return statistics.median(samples)


def main() -> None:
    bangbang.capture_position(1.0, 1.065, 2.4, 1.0)  # precompute once
    fast = median_seconds(lambda: bangbang.capture_position(1.0, 1.065, 2.4, 0.7), 20000, 15)

    def precompute():
        bangbang._cached_gain.cache_clear()
        bangbang.capture_position(1.0, 1.065, 2.4, 1.0)

    pre = median_seconds(precompute, 50, 11)
    search = median_seconds(lambda: bangbang.capture_position_search(1.0, 1.065, 2.4, 1.0), 1, 7)
    alg1 = median_seconds(lambda: orbital_energy.height_constrained_trajectory(-0.25, 1.0, 1.0, 1.1), 2000, 15)
    alg2 = median_seconds(lambda: orbital_energy.leg_length_constrained_trajectory(-0.25, 1.4, 1.0, 1.15, 1.0), 50, 11)

    import make_figures

    def figure():
        bangbang._cached_gain.cache_clear()
        make_figures.fig_3_4()

    fig = median_seconds(figure, 1, 5)
    print(f"capture position, fast, after precompute : {fast * 1e6:8.2f} µs   (target <= 20 µs)")
    print(f"precompute (one integration, 2x400 RK4)   : {pre * 1e3:8.3f} ms")
    print(f"capture position, integration + search    : {search * 1e3:8.1f} ms  ({search / fast:,.0f}x the fast call)")
    print(f"Algorithm 1 (N = 30, x0 = -0.25)          : {alg1 * 1e3:8.4f} ms  (target <= 0.05 ms; thesis Java 0.51 ms)")
    print(f"Algorithm 2 (N = 30, x0 = -0.25)          : {alg2 * 1e3:8.3f} ms")
    print(f"Fig. 3-4 regenerated (240 capture gains)  : {fig:8.3f} s  (cache cleared, incl. PNG)")


if __name__ == "__main__":
    main()
