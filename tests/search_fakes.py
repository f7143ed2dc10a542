"""Synthetic trial functions for the search tests (no simulation).

A trial recovers iff its normalized impulse is at most :func:`threshold` (m/s), which
depends on direction and controller in the thesis's pattern (vertical motion +9 % from
behind, +4 % from the side, −7 % from the front). ``fake.non_monotone: true`` in the
scenario adds a band of falls well below the threshold (0.30-0.36 of it, default
controller only), to check that inversions are reported. ``slow_trial`` sleeps
``fake.sleep_s`` (default 0.25 s) first, for the kill/resume test. The first
``gated_trial`` (of any process) creates ``fake.gate_dir``/started and then waits (up to
120 s) for ``fake.gate_dir``/open, so that a test knows a search is inside its locked
region for as long as the test wants; every later one runs at once.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import yaml

from vhip_wbc.exceptions import ScenarioError

DEFAULT_THRESHOLD = 0.271  # m/s, thesis default controller from behind


def gain(direction_deg: float) -> float:
    """Fractional change vertical_motion vs default: +0.09 rear, +0.04 side, -0.07 front."""
    t = math.radians(direction_deg)
    return 0.025 + 0.08 * math.cos(t) - 0.015 * math.cos(2 * t)


def threshold(direction_deg: float, controller: str) -> float:
    t = math.radians(direction_deg)
    base = DEFAULT_THRESHOLD * (1.0 - 0.2 * math.sin(t) ** 2 + 0.05 * math.cos(t))
    return base * (1.0 + gain(direction_deg)) if controller == "vertical_motion" else base


def load_scenario(path: Path, overrides=()) -> dict:
    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"not YAML ({exc})", source=str(path)) from None
    if not isinstance(data, dict):
        raise ScenarioError("expected a mapping", source=str(path))
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep:
            raise ScenarioError(f"expected KEY=VALUE, got {item!r}", source="--set")
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        parsed = yaml.safe_load(value)
        if parsed is None:
            node.pop(parts[-1], None)
        else:
            node[parts[-1]] = parsed
    if not isinstance(data.get("robot"), str):
        raise ScenarioError("expected a robot name", source=str(path), field="robot")
    if "push" in data and sum(k in data["push"] for k in
                              ("normalized_impulse", "impulse_ns", "force_n")) != 1:
        raise ScenarioError("give exactly one impulse", source=str(path), field="push")
    if data.get("controller", {}).get("type") not in ("default", "vertical_motion"):
        raise ScenarioError("unknown controller", source=str(path), field="controller.type")
    return data


def trial(mapping: dict, *, source: str = "<mapping>", out_dir: Path | None = None,
          log: bool = False) -> dict:
    fake = mapping.get("fake", {}) or {}
    push = mapping["push"]
    if "impulse_ns" in push or "force_n" in push:
        raise ScenarioError("the search must remove impulse_ns/force_n", source=source)
    d = float(push["direction_deg"])
    i = float(push["normalized_impulse"])
    c = mapping["controller"]["type"]
    thr = threshold(d, c)
    recovered = i <= thr
    if fake.get("non_monotone") and c == "default" and 0.30 * thr <= i <= 0.36 * thr:
        recovered = False
    mass = float(fake.get("mass_kg", 127.3))
    mcap = None
    if log and out_dir is not None:
        mcap = Path(out_dir) / "trial.mcap"
        mcap.write_bytes(b"fake mcap " + repr((d, c, i)).encode())
    return {
        "recovered": recovered,
        "reason": "recovered" if recovered else "fell",
        "controller": c,
        "robot": mapping["robot"],
        "direction_deg": d,
        "normalized_impulse": i,
        "impulse_ns": i * mass,
        "max_com_height_m": 1.0 + (0.05 * i if c == "vertical_motion" else 0.0),
        "sim_s": 3.0,
        "wall_s": 0.0,
        "mcap": None if mcap is None else str(mcap),
        "controller_summary": {"impulse_seen": i},  # the search keeps the boundary trial's
    }


def slow_trial(mapping: dict, **kwargs) -> dict:
    time.sleep(float((mapping.get("fake") or {}).get("sleep_s", 0.25)))
    return trial(mapping, **kwargs)


def gated_trial(mapping: dict, **kwargs) -> dict:
    gate = Path((mapping.get("fake") or {})["gate_dir"])
    try:
        os.close(os.open(gate / "started", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:  # not the first trial: no wait
        return trial(mapping, **kwargs)
    deadline = time.monotonic() + 120.0  # a safety net only: the test opens the gate
    while not (gate / "open").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    return trial(mapping, **kwargs)
