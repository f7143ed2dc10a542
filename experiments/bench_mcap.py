"""Benchmark of the MCAP trial log (DESIGN.md §7): write and read a synthetic 2000-tick log.

A 4 s trial at 500 Hz with channel sizes of a floating-base humanoid (qpos 37, qvel 36,
30 actuated joints, 8 contact points) and 25 bodies. Prints the median of several runs
of the encoding, the whole write (encode + MCAP + fsync + rename) and the read.

    python experiments/bench_mcap.py [--runs 7] [--ticks 2000] [--bodies 25]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from vhip_wbc.recording.mcap_log import TrialLog, read_trial_log, write_trial_log


def synthetic_log(n_ticks: int = 2000, n_bodies: int = 25, seed: int = 0) -> TrialLog:
    """A log shaped like a real standing-push trial (values are random)."""
    rng = np.random.default_rng(seed)

    def f(*shape: int) -> np.ndarray:  # smooth random walks, like sampled trajectories
        return np.cumsum(rng.standard_normal((n_ticks, *shape)) * 1e-3, axis=0)

    def i(high: int) -> np.ndarray:
        return rng.integers(0, high, n_ticks)

    channels = {
        "/state": {"qpos": f(37), "qvel": f(36)},
        "/torque": {"desired": f(30), "applied": f(30)},
        "/com": {"position_m": f(3), "velocity_mps": f(3)},
        "/icp": {"icp_m": f(2), "reference_m": f(2), "error_m": f()},
        "/cop": {"desired_m": f(2), "measured_m": f(2), "saturated": i(2).astype(bool)},
        "/momentum_rate": {"desired": f(6), "achieved": f(6)},
        "/height": {"phase": i(5), "zdd_d": f(), "z_ref_m": f()},
        "/qp": {"status": i(4), "iterations": i(50), "solve_time_s": f()},
        "/contact": {"forces_n": f(8, 3), "active": i(2).astype(bool).repeat(8).reshape(-1, 8)},
        "/push": {"force_n": f(3), "point_m": f(3)},
        "/foot_left": {"wrench": f(6)},
        "/foot_right": {"wrench": f(6)},
        "/base": {"pos_m": f(3), "quat": f(4)},
        "/angular_momentum": {"k": f(3)},
        "/timing": {"tick_s": f(), "qp_build_s": f()},
    }
    quat = f(n_bodies, 4)
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    pos = f(n_bodies, 3)
    body_poses = {f"body_{b:02d}_link": (pos[:, b], quat[:, b]) for b in range(n_bodies)}
    return TrialLog(
        time_s=np.arange(n_ticks) * 0.002,
        channels=channels,
        body_poses=body_poses,
        metadata={"scenario": "robot: biped\n" * 50, "robot_mjcf": "<mujoco/>" * 2000},
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--bodies", type=int, default=25)
    args = parser.parse_args()
    log = synthetic_log(args.ticks, args.bodies)
    n_fields = sum(len(c) for c in log.channels.values())
    print(f"{args.ticks} ticks, {len(log.channels)} topics ({n_fields} fields), {args.bodies} bodies, {args.runs} runs")
    results: dict[str, list[tuple[float, float]]] = {"encode": [], "write": [], "read": []}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "trial.mcap"
        steps = {
            "encode": lambda: _encode_only(log),
            "write": lambda: write_trial_log(path, log),
            "read": lambda: read_trial_log(path),
        }
        for _ in range(args.runs):
            for name, step in steps.items():
                w0, c0 = time.perf_counter(), time.process_time()
                step()
                results[name].append((time.perf_counter() - w0, time.process_time() - c0))
        size = path.stat().st_size
    labels = {
        "encode": "encode only (numpy wire encoding)",
        "write": "write_trial_log (total, + fsync)",
        "read": "read_trial_log",
    }
    for name, runs in results.items():
        wall = statistics.median(r[0] for r in runs) * 1e3
        cpu = statistics.median(r[1] for r in runs) * 1e3
        print(f"{labels[name]:34s} median wall {wall:7.1f} ms   cpu {cpu:7.1f} ms")
    print(f"file size: {size / 1e6:.2f} MB")


def _encode_only(log: TrialLog) -> None:
    from vhip_wbc.recording.schemas import (
        FieldSpec,
        encode_channel_messages,
        encode_frame_transforms,
    )

    t = np.asarray(log.time_s)
    ns = np.round(t * 1e9).astype(np.int64)
    n = len(t)
    for fields in log.channels.values():
        specs, cols = [], []
        for k, (name, v) in enumerate(fields.items(), start=3):
            v = np.asarray(v)
            is_int = v.dtype.kind != "f"
            specs.append(FieldSpec(name, k, is_int, v.shape[1:], v.dtype.name))
            cols.append(v.reshape(n, -1).astype("<i8" if is_int else "<f8"))
        encode_channel_messages(t, ns, specs, cols)
    names = list(log.body_poses)
    pos = np.stack([log.body_poses[b][0] for b in names], axis=1)
    quat = np.stack([log.body_poses[b][1] for b in names], axis=1)
    encode_frame_transforms(ns, names, pos, quat)


if __name__ == "__main__":
    main()
