"""What the combined/standing diagnostics of this folder share: their command line, the one
trial they run, and the replay of its recorded MuJoCo states through Pinocchio.

Imported by the scripts next to it (``capture_trace.py``, ``vm_rise_trace.py``,
``delivered.py``, ``posture_trace.py``, ``bow_trace.py``); the script's folder is first on
``sys.path`` when it runs, so ``from trace_common import ...`` finds this file.
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from vhip_wbc.scenario import parse_scenario
from vhip_wbc.trial import Trial, TrialRun, assemble, load_scenario_mapping, simulate


def trace_parser(doc: str | None, *, scenario: str = "scenarios/valkyrie_rear_default.yaml", t0: float = 0.99,
                 t1: float = 2.6, every: float = 0.04) -> argparse.ArgumentParser:
    """``--scenario``, ``--set`` (repeatable scenario overrides), the printed window
    ``--t0``/``--t1`` [s] and the row spacing ``--every`` [s]; the script adds its own."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default=scenario)
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--t0", type=float, default=t0)
    ap.add_argument("--t1", type=float, default=t1)
    ap.add_argument("--every", type=float, default=every)
    return ap


def assemble_trial(scenario: str, overrides: list[str]) -> Trial:
    """The trial of ``scenario`` with ``overrides`` (``key=value``), validated, not yet run."""
    return assemble(parse_scenario(load_scenario_mapping(scenario, overrides), source=scenario))


def simulate_trial(scenario: str, overrides: list[str]) -> tuple[Trial, TrialRun]:
    """:func:`assemble_trial`, simulated to its end."""
    trial = assemble_trial(scenario, overrides)
    return trial, simulate(trial)


def centroidal_angular_momentum(trial: Trial, run: TrialRun) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's centroidal angular momentum k [N m s] (n, 3) of each recorded MuJoCo state
    (a fresh Data: none of the controller's bookkeeping), and its forward difference k̇
    [N m] (n, 3; the last row NaN)."""
    robot, rec = trial.robot, run.recorder
    model = robot.pin_model
    data = model.createData()
    qpos, qvel = rec.trimmed("qpos"), rec.trimmed("qvel")
    n = len(qpos)
    k = np.empty((n, 3))
    for i in range(n):
        pin.computeCentroidalMomentum(model, data, robot.q_pin(qpos[i]), robot.v_pin(qpos[i], qvel[i]))
        k[i] = data.hg.angular
    t = rec.trimmed("t")
    kdot = np.full((n, 3), np.nan)
    kdot[:-1] = (k[1:] - k[:-1]) / float(t[1] - t[0])
    return k, kdot


def pitch_deg(xmat: np.ndarray) -> float:
    """World pitch of a body from its rotation matrix (row-major 9): atan2(R[0,2], R[2,2])."""
    return float(np.degrees(np.arctan2(xmat[2], xmat[8])))
