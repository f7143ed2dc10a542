"""A synthetic trial for the Monte Carlo tests: the fake search trial's threshold scaled by
a factor in [0.8, 1.2] that depends only on ``hardware.seed`` (a draw)."""

from __future__ import annotations

import tests.search_fakes as fakes


def factor(seed: int) -> float:
    return 0.8 + 0.4 * ((seed * 2654435761) % 1000) / 999.0


def trial(mapping: dict, **kwargs) -> dict:
    seed = int((mapping.get("hardware") or {}).get("seed", 0))
    d = float(mapping["push"]["direction_deg"])
    c = mapping["controller"]["type"]
    out = fakes.trial(mapping, **kwargs)
    out["recovered"] = float(mapping["push"]["normalized_impulse"]) <= fakes.threshold(d, c) * factor(seed)
    out["reason"] = "recovered" if out["recovered"] else "fell"
    return out
