"""Shared setup for the search tests: the repository on sys.path, a fake scenario file."""

from __future__ import annotations

import sys
from pathlib import Path

from vhip_wbc.paths import REPO_ROOT

if str(REPO_ROOT) not in sys.path:  # so that "tests.search_fakes:trial" imports everywhere
    sys.path.insert(0, str(REPO_ROOT))

FAKE_TRIAL = "tests.search_fakes:trial"
SLOW_TRIAL = "tests.search_fakes:slow_trial"
GATED_TRIAL = "tests.search_fakes:gated_trial"
FAKE_LOADER = "tests.search_fakes:load_scenario"

SCENARIO = """\
robot: fake_biped
controller:
  type: default
push:
  direction_deg: 0
  duration_s: 0.15
  force_n: 100.0
fake:
  mass_kg: 127.3
  sleep_s: {sleep_s}
  non_monotone: {non_monotone}
"""


def write_scenario(folder: Path, *, sleep_s: float = 0.25, non_monotone: bool = False,
                   name: str = "fake.yaml") -> Path:
    path = folder / name
    path.write_text(SCENARIO.format(sleep_s=sleep_s, non_monotone=str(non_monotone).lower()))
    return path


def search_argv(scenario: Path, out: Path, *extra: str, trial: str = FAKE_TRIAL) -> list[str]:
    return ["search", str(scenario), "--out", str(out), "--trial-fn", trial,
            "--scenario-loader", FAKE_LOADER, "--quiet", *extra]


def tree_snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes (to prove nothing was touched)."""
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}
