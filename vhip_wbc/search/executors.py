"""Where trials run: in this process, in a local process pool, or on a Ray cluster.

Every executor runs the same picklable :class:`TrialTask` through :func:`run_task`, which
imports the trial function named ``"module:function"`` (default
``vhip_wbc.trial:run_scenario_mapping``) inside the worker. The scheduler keeps
:attr:`Executor.slots` trials in flight and collects them with :meth:`Executor.wait`;
results never depend on the executor because the bisection decides what runs next
from each pair's own outcomes only.

- ``serial``: one trial at a time in this process (``--workers 1``);
- ``local``: :class:`concurrent.futures.ProcessPoolExecutor` with spawned workers
  (default; workers = cores); 70-140 µs per task plus a one-off import per worker;
- ``ray``: ``ray.remote`` tasks, one CPU each. ``--ray-address`` joins a cluster; without
  it a local Ray is started with the dashboard off, usage stats off, auth disabled and a
  private ``_temp_dir`` (DESIGN §8); ``ray.init`` costs ~3 s.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import multiprocessing
import os
import tempfile
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vhip_wbc.exceptions import SearchInputError

DEFAULT_TRIAL_FN = "vhip_wbc.trial:run_scenario_mapping"
DEFAULT_SCENARIO_LOADER = "vhip_wbc.trial:load_scenario_mapping"
EXECUTORS = ("local", "ray")

_CACHE: dict[str, Callable[..., Any]] = {}


def resolve_callable(spec: str, *, source: str = "--trial-fn") -> Callable[..., Any]:
    """Import ``"package.module:function"``; a bad spec is a :class:`SearchInputError`."""
    if spec in _CACHE:
        return _CACHE[spec]
    module_name, sep, attr = str(spec).partition(":")
    if not sep or not module_name or not attr:
        raise SearchInputError(f"expected 'module:function', got {spec!r}", source=source)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise SearchInputError(f"cannot import {module_name!r} ({exc})", source=source) from None
    fn = getattr(module, attr, None)
    if not callable(fn):
        raise SearchInputError(f"{module_name!r} has no function {attr!r}", source=source)
    _CACHE[spec] = fn
    return fn


@dataclass(frozen=True)
class TrialTask:
    """One trial to run: the scenario mapping with the search's keys already set."""

    trial_fn: str
    mapping: dict
    source: str
    out_dir: str | None
    log: bool


def run_task(task: TrialTask) -> dict:
    """Run one trial in whatever process this is; returns the trial's result dict."""
    fn = resolve_callable(task.trial_fn)
    out_dir = Path(task.out_dir) if task.out_dir else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    return dict(fn(task.mapping, source=task.source, out_dir=out_dir, log=task.log))


class Executor:
    """Common interface: ``submit(tag, task)``, ``wait() -> [(tag, result)]``, ``close()``."""

    slots: int = 1

    def submit(self, tag: Hashable, task: TrialTask) -> None:
        raise NotImplementedError

    def wait(self) -> list[tuple[Hashable, dict]]:
        """Block until at least one submitted trial finished; return the finished ones."""
        raise NotImplementedError

    def close(self, *, cancel: bool = False) -> None:
        pass


class SerialExecutor(Executor):
    """Runs each trial in this process when :meth:`wait` is called."""

    def __init__(self) -> None:
        self.slots = 1
        self._queue: list[tuple[Hashable, TrialTask]] = []

    def submit(self, tag: Hashable, task: TrialTask) -> None:
        self._queue.append((tag, task))

    def wait(self) -> list[tuple[Hashable, dict]]:
        tag, task = self._queue.pop(0)
        return [(tag, run_task(task))]


class LocalPoolExecutor(Executor):
    """A process pool of ``workers`` spawned processes."""

    def __init__(self, workers: int):
        self.slots = workers
        self._pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
        self._futures: dict[cf.Future, Hashable] = {}

    def submit(self, tag: Hashable, task: TrialTask) -> None:
        self._futures[self._pool.submit(run_task, task)] = tag

    def wait(self) -> list[tuple[Hashable, dict]]:
        done, _ = cf.wait(list(self._futures), return_when=cf.FIRST_COMPLETED)
        out = []
        for future in done:
            tag = self._futures.pop(future)
            out.append((tag, future.result()))
        return out

    def close(self, *, cancel: bool = False) -> None:
        if cancel:  # interrupted (Ctrl-C, SIGTERM): stop running trials too, orphan nothing
            processes = list(getattr(self._pool, "_processes", {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                if proc.is_alive():
                    proc.terminate()
            for proc in processes:
                proc.join(timeout=5.0)
            return
        self._pool.shutdown(wait=True)


class RayExecutor(Executor):
    """Ray tasks (one CPU each); a local Ray if ``address`` is None."""

    def __init__(self, workers: int, address: str | None):
        if address is None:  # Ray 2.61 reads it when ray is imported (DESIGN §8)
            os.environ.setdefault("RAY_AUTH_MODE", "disabled")
        try:
            import ray
        except ImportError:
            raise SearchInputError(
                "ray is not installed (pip install 'vhip_wbc[ray]')", source="--executor"
            ) from None
        self._ray = ray
        self._owns = False
        if not ray.is_initialized():
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address is None:
                os.environ.setdefault("RAY_AUTH_MODE", "disabled")
                self._temp_dir = tempfile.mkdtemp(prefix="vhip_ray_")
                kwargs.update(num_cpus=workers, _temp_dir=self._temp_dir)
                # Workers of a local Ray inherit the environment: let them import what
                # the driver imports (e.g. a trial function outside the package).
                paths = [p for p in (os.getcwd(), os.environ.get("PYTHONPATH")) if p]
                os.environ["PYTHONPATH"] = os.pathsep.join(paths)
            else:
                kwargs.update(address=address)
            ray.init(**kwargs)
            self._owns = True
        total = int(ray.cluster_resources().get("CPU", workers))
        self.slots = max(1, min(workers, total)) if address is None else max(1, total)
        self._remote = ray.remote(num_cpus=1)(run_task)
        self._refs: dict[Any, Hashable] = {}

    def submit(self, tag: Hashable, task: TrialTask) -> None:
        self._refs[self._remote.remote(task)] = tag

    def wait(self) -> list[tuple[Hashable, dict]]:
        ready, _ = self._ray.wait(list(self._refs), num_returns=1)
        return [(self._refs.pop(ref), self._ray.get(ref)) for ref in ready]

    def close(self, *, cancel: bool = False) -> None:
        if cancel:
            for ref in self._refs:
                self._ray.cancel(ref, force=True)
        self._refs.clear()
        if self._owns:
            self._ray.shutdown()


def make_executor(kind: str, workers: int, ray_address: str | None = None) -> Executor:
    if kind not in EXECUTORS:
        raise SearchInputError(f"unknown executor {kind!r}; expected one of "
                               f"{', '.join(EXECUTORS)}", source="--executor")
    if kind == "ray":
        return RayExecutor(workers, ray_address)
    if workers == 1:
        return SerialExecutor()
    return LocalPoolExecutor(workers)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))
