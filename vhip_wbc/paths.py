"""Where the shipped data lives (robots/, scenarios/, experiments/).

The repository is installed editable (``pip install -e .``); the data folders sit beside
the package at the repository root. ``VHIP_WBC_ROBOTS`` overrides the robot folder.
"""

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
ROBOTS_DIR = Path(os.environ.get("VHIP_WBC_ROBOTS", REPO_ROOT / "robots"))
SCENARIOS_DIR = REPO_ROOT / "scenarios"
EXPERIMENTS_DIR = REPO_ROOT / "experiments"
