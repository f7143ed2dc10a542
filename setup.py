"""Build step: ship the repository's data folders inside the package.

The top-level ``robots/``, ``scenarios/`` and ``experiments/baselines/`` stay the single
source in git; building a wheel (``pip wheel .``, ``pip install .``, ``python -m build``)
copies them into ``vhip_wbc/_data/`` of the build, where :mod:`vhip_wbc.paths` finds
them. An editable install reads them from the checkout instead.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
#: repository folder -> folder under vhip_wbc/_data/
DATA_FOLDERS = ("robots", "scenarios", "experiments/baselines")
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.mcap", "*.rrd")


class BuildPyWithData(build_py):
    """``build_py`` that also copies the data folders into ``vhip_wbc/_data``."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        target = Path(self.build_lib) / "vhip_wbc" / "_data"
        for folder in DATA_FOLDERS:
            src = ROOT / folder
            if not src.is_dir():
                raise SystemExit(f"setup.py: data folder {folder}/ is missing from {ROOT}")
            shutil.copytree(src, target / folder, dirs_exist_ok=True, ignore=IGNORE)


setup(cmdclass={"build_py": BuildPyWithData})
