"""The scheduler: one :class:`~vhip_wbc.search.bisection.Bisection` per (direction,
controller), trials fanned out to an executor, every finished trial appended to the
store before anything else happens, outcomes replayed from the store on ``--resume``.

Boundary logs (issue 6 item 3): with ``boundary_logs`` every trial writes its MCAP into
``OUT/trials/<pair>/``; a log is deleted as soon as its trial is off the bracket (a
recovery below ``lo`` or a fall above ``hi``), and when the pair is done the last
recovered and the first failed trial move to ``OUT/boundary/<controller>/d<deg>/`` (and
any failed re-check, the evidence of a non-monotone outcome, beside them).

With the default trial function the trials write their logs deferred
(:func:`~vhip_wbc.recording.mcap_log.write_pending_log`: the log's arrays, ~25 ms, beside
the log's name) and this process writes the MCAP of a log it keeps
(:func:`~vhip_wbc.recording.mcap_log.complete_pending_log`: the same messages) when the
pair is done, when the search is interrupted, and on ``--resume``; most trials' logs
are deleted unwritten. ``OUT/trials`` then holds, for a trial on the current bracket,
its ``.mcap`` or its arrays (``.mcap.pending.npz``, completed by ``--resume``).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from vhip_wbc.outputs import remove_empty_dirs, remove_stale_temps
from vhip_wbc.outputs import write_atomic as _write_atomic
from vhip_wbc.search.bisection import Bisection, BisectionOutcome, impulse_key
from vhip_wbc.search.executors import DEFAULT_TRIAL_FN, Executor, SerialExecutor, TrialTask
from vhip_wbc.search.spec import SearchSpec, trial_mapping
from vhip_wbc.search.store import (
    TrialRecord,
    TrialStore,
    index_records,
    read_records,
    relative_log_path,
    resolve_log_path,
    store_fingerprint,
    trial_key,
)

TRIALS_FILE = "trials.jsonl"
SPEC_FILE = "search.json"

Pair = tuple[float, str]
#: a warm start's neighbour is at most this far (deg) and two direction steps away
MAX_GUESS_ANGLE_DEG = 15.0


def complete_pending_log(path: Path) -> bool:
    """:func:`vhip_wbc.recording.mcap_log.complete_pending_log` (imported when first needed)."""
    from vhip_wbc.recording.mcap_log import complete_pending_log as complete

    return complete(path)


def pending_log_path(path: Path) -> Path:
    from vhip_wbc.recording.mcap_log import pending_log_path as pending

    return pending(path)


class _BackgroundLogs:
    """Completes the kept deferred logs in one helper process (a fork of the local pool's
    preloaded fork server), so that the scheduler goes on feeding the workers meanwhile
    (~100 ms a log, ~1.5 s for the quick start's 16: done in the scheduler's loop they
    left both workers idle at every finished pair; on a thread of this process they hold
    the GIL the scheduler and the pool's threads need).

    ``background`` False: completes each log at once (an executor that runs the trials
    in this process: they take this process's time anyway).
    """

    def __init__(self, background: bool) -> None:
        self.background = background
        self._pool: ProcessPoolExecutor | None = None
        self._futures: list[Future] = []

    def submit(self, path: Path) -> None:
        if not self.background:
            complete_pending_log(path)
            return
        if self._pool is None:
            from vhip_wbc.search.executors import _start_fork_server, pool_context

            ctx = pool_context()
            if ctx.get_start_method() == "forkserver":
                _start_fork_server()
            self._pool = ProcessPoolExecutor(max_workers=1, mp_context=ctx)
        self._futures.append(self._pool.submit(complete_pending_log, Path(path).absolute()))

    def drain(self, *, raise_errors: bool = True) -> None:
        """Wait for every submitted log; the first failure is raised with ``raise_errors``
        (without, a log left unwritten keeps its arrays: the caller completes them)."""
        futures, self._futures = self._futures, []
        error: BaseException | None = None
        for f in futures:
            try:
                exc = f.exception()
            except BaseException as e:  # noqa: BLE001 - cancelled, interrupted while waiting
                exc = e
            error = error or exc
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if error is not None and raise_errors:
            raise error


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a unique temporary file, fsync and rename."""
    _write_atomic(path, text)


def pair_slug(direction_deg: float, controller: str) -> str:
    """Folder of a pair's files: a plug-in's ``pkg.mod:factory`` becomes ``pkg.mod_factory``."""
    safe = "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in controller)
    return f"{safe}/d{direction_deg:06.2f}"


@dataclass(frozen=True)
class PairResult:
    """The search's answer for one (direction, controller)."""

    direction_deg: float
    controller: str
    outcome: BisectionOutcome
    max_impulse_ns: float | None
    robot: str
    robot_mass_kg: float | None
    max_com_height_m: float | None
    boundary: dict
    boundary_energy_j: float | None = None  # energy_j of the largest recovered trial (J)
    boundary_failed_energy_j: float | None = None  # energy_j of the smallest failed trial
    #: the smallest failed trial's first cause (TrialResult.cause), the criterion that
    #: ended it (reason) and its event times (TrialResult.events)
    boundary_failed_cause: str | None = None
    boundary_failed_reason: str | None = None
    boundary_failed_events: dict | None = None
    #: the largest recovered trial's controller summary (TrialResult.controller_summary:
    #: e.g. the walking controller's actions fired, drawn on the polar as in Fig. 6-6)
    boundary_controller_summary: dict | None = None

    def to_dict(self, resolution: float) -> dict:
        o = self.outcome
        return {
            "direction_deg": self.direction_deg,
            "controller": self.controller,
            "status": o.status,
            "max_normalized_impulse": o.max_normalized_impulse,
            "max_impulse_ns": self.max_impulse_ns,
            "min_failed_normalized_impulse": o.min_failed_normalized_impulse,
            "resolution": resolution,
            "trials": o.trials,
            "non_monotone": o.non_monotone,
            "inversions": [list(pair) for pair in o.inversions],
            "robot": self.robot,
            "robot_mass_kg": self.robot_mass_kg,
            "max_com_height_m": self.max_com_height_m,
            "sequence": [[i, ok] for i, ok in o.sequence],
            "boundary_mcap": self.boundary,
            "boundary_energy_j": self.boundary_energy_j,
            "boundary_failed_energy_j": self.boundary_failed_energy_j,
            "boundary_failed_cause": self.boundary_failed_cause,
            "boundary_failed_reason": self.boundary_failed_reason,
            "boundary_failed_events": self.boundary_failed_events,
            "boundary_controller_summary": self.boundary_controller_summary,
        }


@dataclass(frozen=True)
class SearchReport:
    spec: SearchSpec
    pairs: tuple[PairResult, ...]
    trials_run: int
    trials_reused: int
    wall_s: float


class Progress:
    """A one-line progress bar on stderr: trials done, pairs done, ETA (no dependency)."""

    def __init__(self, enabled: bool, stream=None):
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.monotonic()
        self._last = 0.0
        self._width = 0

    def update(self, run: int, reused: int, remaining: int, pairs_done: int, pairs: int,
               final: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not final and now - self._last < (0.2 if self.tty else 10.0):
            return
        self._last = now
        elapsed = now - self.start
        done = run + reused
        total = done + remaining
        frac = done / total if total else 1.0
        width = 24
        bar = "#" * int(round(frac * width))
        eta = (elapsed / run * remaining) if run else float("nan")
        eta_text = "--" if eta != eta else f"{eta:.0f} s"
        line = (f"[{bar:<{width}}] {done}/~{total} trials ({reused} reused)  "
                f"{pairs_done}/{pairs} pairs  {elapsed:.0f} s  ETA {eta_text}")
        if self.tty:
            # pad over the previous, possibly longer, line ("ETA 10 s" -> "ETA 9 s")
            pad = " " * max(0, self._width - len(line))
            self._width = len(line)
            self.stream.write("\r" + line + pad + ("\n" if final else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


class _PairState:
    def __init__(self, pair: Pair, bisection: Bisection | None):
        self.pair = pair
        self.bisection = bisection
        self.logs: dict[float, Path] = {}
        self.records: dict[float, TrialRecord] = {}
        self.in_flight: set[float] = set()


def load_previous(out_dir: Path) -> list[TrialRecord]:
    return read_records(out_dir / TRIALS_FILE)


def run_search(
    spec: SearchSpec,
    base_mapping: dict,
    out_dir: Path,
    executor: Executor,
    *,
    source: str,
    boundary_logs: bool = True,
    progress: Progress | None = None,
    on_trial: Callable[[TrialRecord], None] | None = None,
    warm_start: bool = False,
    share_prefix: bool = True,
) -> SearchReport:
    """Run (or finish) the search ``spec`` into ``out_dir``; the caller validated everything.

    Trials already in ``out_dir/trials.jsonl`` are not run again: their outcomes are fed
    to the bisections as if they had just finished.

    ``warm_start``: pairs are started as executor slots free up (at most one active pair
    per slot), each from the answer of its nearest finished neighbour (same controller,
    within two direction steps and MAX_GUESS_ANGLE_DEG) when there is one (:class:`Bisection` ``guess``: the same
    answers under monotone outcomes, fewer trials).
    """
    started = time.monotonic()
    progress = progress or Progress(False)
    fingerprint = store_fingerprint(spec.scenario_digest, spec.trial_fn)
    work_dir = out_dir.absolute()  # trials write here (workers may run elsewhere: Ray)
    previous = index_records(load_previous(out_dir))
    pairs = [(d, c) for d in spec.directions_deg for c in spec.controllers]
    states = {p: _PairState(p, None if warm_start else Bisection(spec.bracket)) for p in pairs}
    spacing = _direction_spacing(spec.directions_deg)
    plain_estimate = Bisection(spec.bracket).expected_remaining()

    def neighbour_guess(pair: Pair) -> float | None:
        best: tuple[float, float] | None = None
        for other, st in states.items():
            b = st.bisection
            if other[1] != pair[1] or b is None or not b.done or b.status != "converged":
                continue
            dist = abs((other[0] - pair[0] + 180.0) % 360.0 - 180.0)
            if dist <= min(2.0 * spacing, MAX_GUESS_ANGLE_DEG) + 1e-9 and (best is None or dist < best[0]):
                best = (dist, b.lo)
        return None if best is None else best[1]

    def start_pair() -> bool:
        """Start one more pair if fewer pairs than slots are active (warm_start)."""
        active = sum(1 for st in states.values() if st.bisection is not None and not st.bisection.done)
        waiting = [p for p in pairs if states[p].bisection is None]
        if active >= executor.slots or not waiting:
            return False
        guesses = [(p, neighbour_guess(p)) for p in waiting]
        pair, guess = next(((p, g) for p, g in guesses if g is not None), (waiting[0], None))
        states[pair].bisection = Bisection(spec.bracket, guess=guess)
        return True
    run = reused = 0
    in_flight = 0
    store = TrialStore(out_dir / TRIALS_FILE)
    store.open_for_append()
    background = _BackgroundLogs(not isinstance(executor, SerialExecutor))

    def tidy(state: _PairState) -> None:
        b = state.bisection
        assert b is not None
        for impulse, path in list(state.logs.items()):
            rec = state.records[impulse]
            stale = (rec.recovered and impulse < impulse_key(b.lo)) or \
                    (not rec.recovered and impulse > impulse_key(b.hi))
            if b.done:
                stale = stale or impulse not in _boundary_impulses(b.outcome())
            if stale:
                path.unlink(missing_ok=True)
                pending_log_path(path).unlink(missing_ok=True)
                del state.logs[impulse]
        if b.done and boundary_logs:  # the logs kept: written now, while other pairs run
            for path in state.logs.values():
                background.submit(path)

    def finish_logs(state: _PairState) -> dict:
        assert state.bisection is not None
        o = state.bisection.outcome()
        d, c = state.pair
        dest_dir = out_dir / "boundary" / pair_slug(d, c)
        out: dict = {"recovered": None, "failed": None, "inversions": []}
        if not boundary_logs:
            return out
        roles = _boundary_roles(o)
        for impulse, role in roles:
            src = state.logs.get(impulse)
            dest = dest_dir / f"{role}_i{impulse:.6f}.mcap"
            if src is not None and complete_pending_log(src):
                dest_dir.mkdir(parents=True, exist_ok=True)
                os.replace(src, dest)
            if dest.exists():
                rel = str(dest.relative_to(out_dir))
                if role == "inversion_failed":
                    out["inversions"].append(rel)
                else:
                    out[role] = rel
        shutil.rmtree(out_dir / "trials" / pair_slug(d, c), ignore_errors=True)
        return out

    def accept(state: _PairState, record: TrialRecord) -> None:
        impulse = impulse_key(record.normalized_impulse)
        state.records[impulse] = record
        log = resolve_log_path(record.result.get("mcap"), out_dir)
        if log is not None:  # only ever a file inside out_dir (see store.resolve_log_path)
            state.logs[impulse] = log
        assert state.bisection is not None
        state.bisection.record(impulse, record.recovered)
        tidy(state)

    def complete_kept_logs() -> None:
        """Interrupted: write the MCAP of every deferred log still there (the finished trials'
        on a bracket, and any not yet fed to its bisection: what a search that wrote every
        MCAP directly would leave); best effort: one that fails keeps its arrays, which
        ``--resume`` completes."""
        from vhip_wbc.recording.mcap_log import PENDING_SUFFIX

        trials = out_dir / "trials"
        for pending in sorted(trials.rglob(f"*{PENDING_SUFFIX}")) if trials.is_dir() else []:
            try:
                complete_pending_log(pending.with_name(pending.name[: -len(PENDING_SUFFIX)]))
            except Exception:  # noqa: BLE001 - never hide the interruption itself
                pass

    def remaining() -> int:
        return sum(plain_estimate if s.bisection is None else s.bisection.expected_remaining()
                   for s in states.values())

    def pairs_done() -> int:
        return sum(s.bisection is not None and s.bisection.done for s in states.values())

    try:
        while True:
            # Feed every outcome already on record, and submit what is missing.
            progressed = True
            while progressed:
                progressed = False
                for pair in pairs:
                    state = states[pair]
                    if state.bisection is None:
                        continue
                    for impulse in state.bisection.pending():
                        key = trial_key(pair[0], pair[1], impulse)
                        if key in previous and impulse not in state.in_flight:
                            accept(state, previous[key])
                            reused += 1
                            progressed = True
                            break
                if not progressed and warm_start:
                    progressed = start_pair()
            for pair in pairs:
                state = states[pair]
                if state.bisection is None:
                    continue
                for impulse in state.bisection.pending():
                    if in_flight >= executor.slots:
                        break
                    if impulse in state.in_flight:
                        continue
                    d, c = pair
                    trial_dir = work_dir / "trials" / pair_slug(d, c) / f"i{impulse:.6f}"
                    task = TrialTask(
                        trial_fn=spec.trial_fn,
                        mapping=trial_mapping(base_mapping, d, c, impulse),
                        source=f"{source} [search {c} {d:g} deg i={impulse:g} m/s]",
                        out_dir=str(trial_dir) if boundary_logs else None,
                        log=boundary_logs,
                        share_prefix=share_prefix,
                        defer_log=boundary_logs and spec.trial_fn == DEFAULT_TRIAL_FN,
                    )
                    executor.submit((pair, impulse), task)
                    state.in_flight.add(impulse)
                    in_flight += 1
            if in_flight == 0:
                break
            for (pair, impulse), result in executor.wait():
                in_flight -= 1
                state = states[pair]
                state.in_flight.discard(impulse)
                result = dict(result)
                if "mcap" in result:  # stored relative to out_dir: the folder can move
                    result["mcap"] = relative_log_path(result["mcap"], out_dir)
                record = TrialRecord(direction_deg=pair[0], controller=pair[1],
                                     normalized_impulse=impulse,
                                     recovered=bool(result["recovered"]), result=result,
                                     fingerprint=fingerprint)
                store.append(record)  # durable before the bisection moves on
                run += 1
                if on_trial is not None:
                    on_trial(record)
                accept(state, record)
            progress.update(run, reused, remaining(), pairs_done(), len(pairs))
    except BaseException:
        executor.close(cancel=True)  # running trials stopped (pool workers terminated)
        store.close()
        background.drain(raise_errors=False)
        remove_stale_temps(out_dir / "trials")  # what the stopped trials were writing
        complete_kept_logs()  # the finished trials' logs on the bracket, as MCAP files
        raise
    executor.close()
    store.close()
    background.drain()
    results = []
    for pair in pairs:
        state = states[pair]
        results.append(_pair_result(state, finish_logs(state)))
    remove_empty_dirs(out_dir / "trials")  # per-pair folders are empty once logs moved
    progress.update(run, reused, 0, len(pairs), len(pairs), final=True)
    return SearchReport(spec=spec, pairs=tuple(results), trials_run=run, trials_reused=reused,
                        wall_s=time.monotonic() - started)


def _direction_spacing(directions_deg: tuple[float, ...] | list[float]) -> float:
    """Smallest angular gap between two of the directions (deg; 360 for one direction)."""
    ds = sorted({float(d) % 360.0 for d in directions_deg})
    if len(ds) < 2:
        return 360.0
    gaps = [b - a for a, b in zip(ds[:-1], ds[1:], strict=True)] + [ds[0] + 360.0 - ds[-1]]
    return min(gaps)


def _boundary_roles(o: BisectionOutcome) -> list[tuple[float, str]]:
    roles = []
    if o.max_normalized_impulse is not None:
        roles.append((o.max_normalized_impulse, "recovered"))
    if o.min_failed_normalized_impulse is not None:
        roles.append((o.min_failed_normalized_impulse, "failed"))
    failed_inverted = sorted({f for f, _ in o.inversions})
    roles.extend((f, "inversion_failed") for f in failed_inverted
                 if f != o.min_failed_normalized_impulse)
    return roles


def _boundary_impulses(o: BisectionOutcome) -> set[float]:
    return {i for i, _ in _boundary_roles(o)}


def _pair_result(state: _PairState, boundary: dict) -> PairResult:
    o = state.bisection.outcome()
    mass = None
    robot = ""
    for rec in state.records.values():
        robot = robot or str(rec.result.get("robot", ""))
        ns = rec.result.get("impulse_ns")
        i_res = rec.result.get("normalized_impulse")  # the result's own (a ball's: measured)
        if ns is not None and i_res and float(i_res) > 0:
            mass = float(ns) / float(i_res)
            break
        if ns is not None and rec.normalized_impulse > 0:
            mass = float(ns) / rec.normalized_impulse
            break
    best = o.max_normalized_impulse
    max_ns = None
    com = None
    if best is not None:
        rec = state.records.get(best)
        if rec is not None and rec.result.get("impulse_ns") is not None:
            max_ns = float(rec.result["impulse_ns"])
        elif mass is not None:
            max_ns = best * mass
        elif best == 0.0:
            max_ns = 0.0
        if rec is not None and rec.result.get("max_com_height_m") is not None:
            com = float(rec.result["max_com_height_m"])
    def energy(key: float | None) -> float | None:
        rec = None if key is None else state.records.get(key)
        e = None if rec is None else rec.result.get("energy_j")
        return None if e is None else float(e)

    failed = (None if o.min_failed_normalized_impulse is None
              else state.records.get(o.min_failed_normalized_impulse))
    fres = {} if failed is None else failed.result

    return PairResult(
        direction_deg=state.pair[0], controller=state.pair[1], outcome=o,
        max_impulse_ns=max_ns, robot=robot,
        robot_mass_kg=None if mass is None else round(mass, 6),
        max_com_height_m=com, boundary=boundary,
        boundary_energy_j=energy(best),
        boundary_failed_energy_j=energy(o.min_failed_normalized_impulse),
        boundary_failed_cause=fres.get("cause"),
        boundary_failed_reason=fres.get("reason"),
        boundary_failed_events=fres.get("events"),
        boundary_controller_summary=(None if best is None or state.records.get(best) is None
                                     else state.records[best].result.get("controller_summary")),
    )


def spec_path(out_dir: Path) -> Path:
    return out_dir / SPEC_FILE


def read_spec(out_dir: Path) -> SearchSpec | None:
    path = spec_path(out_dir)
    if not path.exists():
        return None
    return SearchSpec.from_dict(json.loads(path.read_text(encoding="utf-8")))
