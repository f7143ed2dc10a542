"""Which proxsuite build solves the QP: bit-reproducible trials (issue "Nothing lost").

Measured here (proxsuite 0.8.0, numpy 2.4, this 2-core AVX-512 VM): ``import proxsuite``
loads ``proxsuite_pywrap_avx512`` (else ``_avx2``). With *identical* inputs (H, g, A, b,
bounds, settings, bit for bit) those SIMD builds return a solution ``x`` whose last bits
depend on where the C heap puts the solver's internal work buffers: 18 processes that
only differed by a few ``malloc`` calls before building the QP gave 2 different ``x``
with each SIMD build (11/7 split) and one ``x`` with the SSE2 build ``proxsuite_pywrap``.
glibc's malloc guarantees 16-byte alignment; 32/64-byte AVX packets over such buffers
are peeled at an address-dependent offset, so sums are added in an address-dependent
order. Which address a process gets depends on allocations by other threads (importing
pinocchio and mujoco starts one), hence "one of two bit patterns" across fresh
processes even with ASLR off, fixed hashing and pinned BLAS threads. A closed loop
amplifies the 1e-16 difference in the first tick's torques to 1e-13 in the energy.

:func:`install` makes ``import proxsuite`` give the SSE2 build (16-byte packets are
always aligned): trials are then the same bit for bit in every process, executor and
worker count. Cost: the warm-started solve took 85-108 µs instead of 70-73 µs in a
micro-benchmark (a few percent of a tick). ``VHIP_WBC_QP_SIMD=1`` keeps proxsuite's own
choice (faster, not reproducible bit for bit).

It must run before anything imports ``proxsuite``; ``vhip_wbc/__init__.py`` calls it.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import types
from typing import Any

ENV_SIMD = "VHIP_WBC_QP_SIMD"
PORTABLE_MODULE = "proxsuite_pywrap"


def install() -> str | None:
    """Route ``import proxsuite`` to the SSE2 build; return its name (None: not done).

    Does nothing if proxsuite is already imported, if ``VHIP_WBC_QP_SIMD=1``, or if the
    installed proxsuite has no such build. The submodule is imported lazily, on the first
    attribute access (``proxsuite.proxqp``), so that ``import vhip_wbc`` stays cheap.
    """
    if os.environ.get(ENV_SIMD, "") not in ("", "0") or "proxsuite" in sys.modules:
        return None
    spec = importlib.util.find_spec("proxsuite")
    if spec is None or not spec.submodule_search_locations:
        return None
    locations = list(spec.submodule_search_locations)
    if not any(
        name.startswith(PORTABLE_MODULE + ".") for loc in locations
        for name in _listdir(loc)
    ):
        return None
    package = types.ModuleType("proxsuite")
    package.__path__ = locations
    package.__file__ = spec.origin
    package.__spec__ = spec
    state: dict[str, Any] = {}

    def __getattr__(name: str) -> Any:  # noqa: N807 - module-level __getattr__ (PEP 562)
        if name.startswith("__"):
            raise AttributeError(name)
        if "module" not in state:
            import numpy  # noqa: F401  (proxsuite's own __init__ does this for OpenMP)

            os.environ.setdefault("KMP_DUPLICATE_LIB_OK", "True")
            state["module"] = importlib.import_module(f"proxsuite.{PORTABLE_MODULE}")
        return getattr(state["module"], name)

    package.__getattr__ = __getattr__  # type: ignore[method-assign]
    sys.modules["proxsuite"] = package
    return f"proxsuite.{PORTABLE_MODULE}"


def backend() -> str:
    """The name of the proxsuite build in use (imports it)."""
    import proxsuite

    sub = getattr(proxsuite, "_submodule", None)
    if sub is not None:
        return str(sub.__name__)
    return str(proxsuite.proxqp.__name__).rsplit(".", 1)[0]


def _listdir(path: str) -> list[str]:
    try:
        return os.listdir(path)
    except OSError:
        return []
