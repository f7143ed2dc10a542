"""vhip_wbc: humanoid push recovery with CoM height variation (van Hofslot 2019)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("vhip_wbc")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+src"

from vhip_wbc.paths import REPO_ROOT, ROBOTS_DIR, SCENARIOS_DIR  # noqa: E402
from vhip_wbc.qp_backend import install as _install_qp_backend  # noqa: E402

_install_qp_backend()  # bit-reproducible QP solutions (see vhip_wbc/qp_backend.py)

__all__ = ["REPO_ROOT", "ROBOTS_DIR", "SCENARIOS_DIR", "__version__"]
