"""One-time JIT compilation of the tick's numba kernels, per kernel, in CPU seconds.

    PYTHONPATH=$PWD python experiments/speed/jit_cost.py [--pythonpath OTHER_CHECKOUT] [--top 40]

Runs two child processes on a fresh, empty ``NUMBA_CACHE_DIR`` (a temporary folder, removed
at the end unless ``--keep-cache``):

* **cold**: the import of the trial loop, then the workload below; every kernel compiles and
  writes its cache entry;
* **warm**: the same in a new process on the same cache (what every later process and every
  pool worker pays: the cache loads).

The workload is the one of the fifth session's measurement (a 10-tick unpushed stand of the
default controller on valkyrie_scale, ``bench_scenario("valkyrie_scale", 0.02)``: "first
trial"), then what the README quick start adds (valkyrie_rear_default with each of its two
controllers, a push in the first ticks: "quick-start rest"), then walking and ``combined``
("other").

In the child, ``numba``'s ``Dispatcher.compile`` (every signature of every kernel, callees
included: a caller's typing compiles its callees first) is wrapped: per (kernel, signature)
the CPU time (``time.process_time``) spent in it **exclusive** of the nested compilations of
its callees, split into LLVM's part (``CPUCodeLibrary.add_llvm_module``: function passes,
``finalize``: linking the callees' modules in, the module passes and machine code) and the
rest (numba's typing and lowering, the cache write), and whether it was compiled or loaded
from the cache. Totals are the child's CPU (user + sys, ``resource``) per phase. The 1-min
load average is printed before and after (the machine is shared: CPU time, not wall time).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, resource, sys, time

def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime

phases = {}
t0 = cpu(); w0 = time.perf_counter()
from numba.core import codegen as _cg
from numba.core.dispatcher import Dispatcher

stack = []          # [key, start, child_time, llvm_time]
records = {}        # key -> dict
entries = {}        # kernels called from Python: name -> CPU s inclusive of their callees

def _key(disp, sig):
    return f"{disp.py_func.__module__.rsplit('.', 1)[-1]}.{disp.py_func.__qualname__}{sig}"

orig_compile = Dispatcher.compile
def compile_(self, sig):
    hits = sum(self._cache_hits.values())
    misses = sum(self._cache_misses.values())
    frame = [None, time.process_time(), 0.0, 0.0]
    stack.append(frame)
    try:
        return orig_compile(self, sig)
    finally:
        stack.pop()
        total = time.process_time() - frame[1]
        if stack:
            stack[-1][2] += total
        elif new_misses_ := sum(self._cache_misses.values()) - misses:
            entries[self.py_func.__name__] = entries.get(self.py_func.__name__, 0.0) + total
        excl = total - frame[2]
        new_hits = sum(self._cache_hits.values()) - hits
        new_misses = sum(self._cache_misses.values()) - misses
        try:
            key = _key(self, tuple(sig) if not isinstance(sig, tuple) else sig)
        except Exception:
            key = f"{self.py_func.__qualname__}{sig}"
        rec = records.setdefault(key, {"calls": 0, "excl_s": 0.0, "llvm_s": 0.0, "loaded": 0, "compiled": 0})
        rec["calls"] += 1
        rec["excl_s"] += excl
        rec["llvm_s"] += frame[3]
        rec["loaded"] += new_hits  # loaded from the cache
        rec["compiled"] += new_misses  # compiled (0 and 0: the signature was there already)
Dispatcher.compile = compile_

def _timed_llvm(fn):
    def wrapper(*a, **k):
        s = time.process_time()
        try:
            return fn(*a, **k)
        finally:
            d = time.process_time() - s
            if stack:
                stack[-1][3] += d
                # nested: an LLVM call inside compile() is that compile's own work
    return wrapper
_cg.CPUCodeLibrary.add_llvm_module = _timed_llvm(_cg.CPUCodeLibrary.add_llvm_module)
_cg.CPUCodeLibrary.finalize = _timed_llvm(_cg.CPUCodeLibrary.finalize)
phases["numba import + hooks"] = cpu() - t0

t = cpu()
from vhip_wbc.bench import bench_scenario
from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import assemble, simulate
phases["import vhip_wbc.trial"] = cpu() - t

t = cpu()
simulate(assemble(bench_scenario("valkyrie_scale", 0.02)))
phases["first trial (10-tick stand, default)"] = cpu() - t

t = cpu()
for ctrl in ("default", "vertical_motion"):
    m = {"robot": "valkyrie_scale", "motion": "standing", "controller": {"type": ctrl}, "duration_s": 0.06,
         "push": {"direction_deg": 0, "normalized_impulse": 0.25, "duration_s": 0.03, "start_s": 0.01}}
    simulate(assemble(parse_scenario(m, source="<jit_cost>")))
phases["quick-start rest (pushed, both controllers)"] = cpu() - t

if "--other" in sys.argv:
    t = cpu()
    from pathlib import Path
    from vhip_wbc.scenario import load_scenario
    sc = load_scenario(Path("scenarios/walking_push_front_vertical.yaml"))
    import dataclasses
    simulate(assemble(dataclasses.replace(sc, duration_s=0.06)))
    m = {"robot": "valkyrie_scale", "motion": "standing", "controller": {"type": "combined"}, "duration_s": 0.06}
    simulate(assemble(parse_scenario(m, source="<jit_cost>")))
    phases["other (walking, combined)"] = cpu() - t

phases["total"] = cpu() - t0
sigs = {}
import vhip_wbc.control._kernels_impl as K
for name in dir(K):
    d = getattr(K, name)
    if isinstance(d, Dispatcher):
        sigs[name] = [str(s) for s in d.signatures]
print("JSON" + json.dumps({"phases": phases, "records": records, "signatures": sigs, "entries": entries,
                           "wall_s": time.perf_counter() - w0}))
"""


def _run(pythonpath: str, cache: str, other: bool) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=pythonpath)
    args = [sys.executable, "-c", CHILD] + (["--other"] if other else [])
    out = subprocess.run(args, env=env, cwd=pythonpath, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.exit(out.stderr)
    line = next(x for x in out.stdout.splitlines() if x.startswith("JSON"))
    return json.loads(line[4:])


def _report(label: str, res: dict, top: int) -> None:
    print(f"\n== {label}: CPU per phase (user + sys), wall {res['wall_s']:.2f} s")
    for k, v in res["phases"].items():
        print(f"  {v:7.2f} s  {k}")
    recs = sorted(res["records"].items(), key=lambda kv: -kv[1]["excl_s"])
    n_comp = sum(r["compiled"] for _, r in recs)
    n_load = sum(r["loaded"] for _, r in recs)
    tot = sum(r["excl_s"] for _, r in recs)
    llvm = sum(r["llvm_s"] for _, r in recs)
    print(f"  in Dispatcher.compile: {tot:.2f} s CPU ({llvm:.2f} s of it LLVM); "
          f"{n_comp} signatures compiled, {n_load} loaded from the cache")
    print(f"  {'excl. s':>8} {'LLVM s':>7}  c/l  kernel(signature)")
    for k, r in recs[:top]:
        sig = k if len(k) < 150 else k[:147] + "..."
        print(f"  {r['excl_s']:8.3f} {r['llvm_s']:7.3f}  {r['compiled']}/{r['loaded']}  {sig}")
    ent = sorted(res.get("entries", {}).items(), key=lambda kv: -kv[1])
    if ent and top:
        print("  kernels called from Python, CPU s inclusive of the callees they compiled first: "
              + ", ".join(f"{k} {v:.2f}" for k, v in ent))
    multi = {k: v for k, v in res["signatures"].items() if len(v) > 1}
    if multi:
        print("  kernels with more than one signature: " + ", ".join(f"{k} ({len(v)})" for k, v in multi.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pythonpath", default=str(Path(__file__).resolve().parents[2]),
                    help="the checkout to measure (default: this one)")
    ap.add_argument("--top", type=int, default=25, help="rows of the per-kernel table")
    ap.add_argument("--other", action="store_true", help="also compile for walking and combined")
    ap.add_argument("--repeat", type=int, default=1,
                    help="cold runs, each on its own empty cache; the table shows the run of least total CPU")
    ap.add_argument("--keep-cache", action="store_true")
    ap.add_argument("--json", help="write both children's raw numbers here")
    a = ap.parse_args()
    print(f"checkout {a.pythonpath}; load before {os.getloadavg()[0]:.2f}")
    colds = []
    cache = ""
    for _ in range(a.repeat):
        if cache:
            shutil.rmtree(cache, ignore_errors=True)
        cache = tempfile.mkdtemp(prefix="jit_cost_")
        colds.append(_run(a.pythonpath, cache, a.other))
    try:
        warm = _run(a.pythonpath, cache, a.other)  # on the last cold run's cache
    finally:
        if a.keep_cache:
            print(f"cache kept: NUMBA_CACHE_DIR={cache}")
        else:
            shutil.rmtree(cache, ignore_errors=True)
    totals = [c["phases"]["total"] for c in colds]
    cold = min(colds, key=lambda c: c["phases"]["total"])
    if len(colds) > 1:
        print("cold totals (CPU s): " + ", ".join(f"{x:.2f}" for x in totals))
    _report("cold (empty cache)", cold, a.top)
    _report("warm (the cache of the cold run)", warm, 5)
    print(f"\none-time compilation = cold − warm total: {cold['phases']['total'] - warm['phases']['total']:.2f} s CPU; "
          f"load after {os.getloadavg()[0]:.2f}")
    if a.json:
        Path(a.json).write_text(json.dumps({"cold": cold, "warm": warm}, indent=1))


if __name__ == "__main__":
    main()
