"""What the local pool's fork server loads once, before it forks the pool's workers.

:class:`vhip_wbc.search.executors.LocalPoolExecutor` starts its workers from a
``multiprocessing`` *forkserver* that imports this module first: the trial modules
(MuJoCo, Pinocchio, proxsuite, numba; the log writer) and one 2-tick trial of the default robot, which
loads the compiled kernels from numba's cache (or compiles them into it, once). Every worker
is then a fork of that process and starts with all of it in memory, instead of paying the
imports and the cache load itself (≈ 1-2 s of CPU per spawned worker on this machine,
experiments/speed/README.md). A worker forked from here is a process that has already run
one trial, which every long-lived pool worker is after its first task; trials do not depend
on what ran before them in a process (the shared prefix relies on the same).

The fork server is a fresh interpreter (started like ``spawn``, with the parent's
``sys.path``), single-threaded when it forks. Nothing here may take it down: a failure (or a
Ctrl-C while it starts) only means the workers load things themselves, as spawned ones do.
"""

from __future__ import annotations

#: the trial the fork server runs once (default robot, both controllers' kernels)
WARM_UP = {"robot": "valkyrie_scale", "motion": "standing", "controller": {"type": "vertical_motion"},
           "duration_s": 0.004}


def warm_up() -> None:
    """Import the trial modules and run :data:`WARM_UP` (loads numba's kernels)."""
    import vhip_wbc.recording.trial_log  # noqa: F401 - the log writer: ~60 ms to import in every trial's fork
    import vhip_wbc.shared_prefix  # noqa: F401
    from vhip_wbc.trial import run_scenario_mapping

    run_scenario_mapping(dict(WARM_UP), source="<pool warm-up>")


try:
    warm_up()
except BaseException:  # noqa: BLE001, S110 - the workers then load what is missing themselves
    pass
