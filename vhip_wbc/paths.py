"""Where the shipped data lives (robots/, scenarios/, experiments/baselines/), and how user
arguments that name them are resolved.

Two layouts are supported:

- an installed wheel (``pip install vhip_wbc`` or ``pip install .``): the build copies the
  repository's top-level ``robots/``, ``scenarios/`` and ``experiments/baselines/`` into
  ``vhip_wbc/_data/`` (see ``setup.py``), so :data:`DATA_ROOT` is that folder;
- a source checkout or an editable install: the folders sit beside the package at the
  repository root, which is then :data:`DATA_ROOT`.

``VHIP_WBC_ROBOTS`` overrides the robot folder. User arguments resolve the same way from
any working directory: a path that exists relative to the working directory wins, else
the same relative path under :data:`DATA_ROOT`, else a built-in name
(``valkyrie_rear_default`` for ``scenarios/valkyrie_rear_default.yaml``).
"""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
_PACKAGED = PACKAGE_DIR / "_data"

#: The repository root of a source checkout, or None when running from an installed wheel.
REPO_ROOT: Path | None = (
    PACKAGE_DIR.parent if (PACKAGE_DIR.parent / "pyproject.toml").is_file()
    and (PACKAGE_DIR.parent / "robots").is_dir() else None
)
#: The folder that holds robots/, scenarios/ and experiments/baselines/.
DATA_ROOT: Path = _PACKAGED if (_PACKAGED / "robots").is_dir() else (REPO_ROOT or _PACKAGED)
ROBOTS_DIR = Path(os.environ.get("VHIP_WBC_ROBOTS") or DATA_ROOT / "robots")
SCENARIOS_DIR = DATA_ROOT / "scenarios"
BASELINES_DIR = DATA_ROOT / "experiments" / "baselines"
#: The repository's experiments/ folder (only baselines/ ship in a wheel).
EXPERIMENTS_DIR = DATA_ROOT / "experiments"


def available_scenarios() -> list[str]:
    """Names of the built-in scenarios (``scenarios/<name>.yaml``)."""
    if not SCENARIOS_DIR.is_dir():
        return []
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.yaml"))


def available_baselines() -> list[str]:
    """Names of the built-in regression baselines (``experiments/baselines/<name>.json``)."""
    if not BASELINES_DIR.is_dir():
        return []
    return sorted(p.stem for p in BASELINES_DIR.glob("*.json"))


def _resolve(arg: str | Path, folder: Path, suffixes: tuple[str, ...]) -> Path | None:
    p = Path(arg).expanduser()
    if p.is_file():
        return p.resolve()
    if p.is_absolute():
        return None
    under_data = DATA_ROOT / p  # e.g. "scenarios/x.yaml" as written in the README
    if under_data.is_file():
        return under_data.resolve()
    if len(p.parts) == 1:  # a bare name, with or without its suffix
        for candidate in (folder / p.name, *(folder / f"{p.name}{s}" for s in suffixes)):
            if candidate.is_file():
                return candidate.resolve()
    return None


def resolve_scenario(arg: str | Path) -> Path:
    """The scenario file ``arg`` names: a path relative to the working directory (or
    absolute) wins, else a built-in scenario (``scenarios/NAME.yaml`` or ``NAME``).

    An argument that resolves nowhere is returned unchanged, so the reader reports it
    (with the name the user typed) as a missing file.
    """
    return _resolve(arg, SCENARIOS_DIR, (".yaml", ".yml")) or Path(arg)


def resolve_baseline(arg: str | Path) -> Path:
    """Like :func:`resolve_scenario` for regression baselines (``experiments/baselines``)."""
    return _resolve(arg, BASELINES_DIR, (".json",)) or Path(arg)
