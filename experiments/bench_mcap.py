"""Benchmark of the MCAP trial log: write and read a synthetic 2000-tick log.

A 4 s trial at 500 Hz with the topics and fields a standing trial records (qpos 37, qvel
36, 30 actuated joints, 8 contact points, 25 bodies) and, with ``--robot``, that robot's
MJCF in the metadata and its joint names, so the writer also derives the Foxglove view
(robot SceneUpdate, balance SceneUpdate per tick, JointStates) and the robot geometry
attachment, as for a real trial. Prints the median of several runs of the encoding of
the numeric channels, the whole write (encode + Foxglove view + MCAP + fsync + rename) and
the read.

    python experiments/bench_mcap.py [--runs 7] [--ticks 2000] [--bodies 25] [--robot talos]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from vhip_wbc.recording import mcap_log
from vhip_wbc.recording.mcap_log import TrialLog, read_trial_log, write_trial_log


def synthetic_log(n_ticks: int = 2000, n_bodies: int = 25, seed: int = 0, robot: str | None = None) -> TrialLog:
    """A log shaped like a real standing-push trial (values are random)."""
    rng = np.random.default_rng(seed)

    def f(*shape: int) -> np.ndarray:  # smooth random walks, like sampled trajectories
        return np.cumsum(rng.standard_normal((n_ticks, *shape)) * 1e-3, axis=0)

    def i(high: int) -> np.ndarray:
        return rng.integers(0, high, n_ticks)

    channels = {
        "/state": {"qpos": f(37), "qvel": f(36)},
        "/torque": {"desired": f(30), "applied": f(30), "clamped": i(2)},
        "/com": {"position": f(3), "velocity": f(3)},
        "/icp": {"position": f(2), "reference": f(2), "error": f()},
        "/cop": {"desired": f(2), "unclamped": f(2), "measured": f(2), "saturated": i(2)},
        "/polygon": {"vertices": f(9, 2), "n_vertices": i(9), "margin": f()},
        "/momentum": {"ldot_desired": f(3), "ldot_achieved": f(3), "kdot_achieved": f(3)},
        "/height": {"phase": i(5), "zdd_desired": f(), "z_ref": f()},
        "/qp": {"status": i(4), "iterations": i(50), "solve_time": f(), "base_residual": f(), "rho_min": f()},
        "/contact": {"qp_forces": f(8, 3), "mj_forces": f(8, 3), "points": f(8, 3), "friction_ratio": f()},
        "/push": {"force": f(3) * (np.arange(n_ticks) % 1000 < 75)[:, None], "point": f(3)},
    }
    quat = f(n_bodies, 4)
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    pos = f(n_bodies, 3)
    body_poses = {f"body_{b:02d}_link": (pos[:, b], quat[:, b]) for b in range(n_bodies)}
    metadata = {"scenario": "robot: biped\n" * 50, "robot_mjcf": "<mujoco/>" * 2000}
    if robot is not None:
        import mujoco

        from vhip_wbc.robot.description import load_description

        path = load_description(robot).mjcf_path
        m = mujoco.MjModel.from_xml_path(str(path))
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)]
        body_poses = {b: (pos[:, k % n_bodies], quat[:, k % n_bodies]) for k, b in enumerate(names)}
        joints = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(1, m.njnt)]
        nq, nv, nj = m.nq, m.nv, len(joints)
        channels["/state"] = {"qpos": f(nq), "qvel": f(nv)}
        channels["/torque"] = {"desired": f(nj), "applied": f(nj), "clamped": i(2)}
        metadata = {"scenario": "robot: biped\n" * 50, "robot_mjcf": Path(path).read_text(),
                    "joint_names": json.dumps(joints)}
    return TrialLog(
        time_s=np.arange(n_ticks) * 0.002,
        channels=channels,
        body_poses=body_poses,
        metadata=metadata,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--bodies", type=int, default=25)
    parser.add_argument("--robot", default=None,
                        help="a robot whose MJCF, bodies and joints go in the log (e.g. valkyrie_scale, talos)")
    args = parser.parse_args()
    log = synthetic_log(args.ticks, args.bodies, robot=args.robot)
    with tempfile.TemporaryDirectory() as tmp:  # warm-up: the writer compiles the robot's geometry once
        write_trial_log(Path(tmp) / "warmup.mcap", log)
    n_fields = sum(len(c) for c in log.channels.values())
    print(f"{args.ticks} ticks, {len(log.channels)} topics ({n_fields} fields), {len(log.body_poses)} bodies, "
          f"robot {args.robot}, {args.runs} runs")
    results: dict[str, list[tuple[float, float]]] = {"encode": [], "write": [], "read": []}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "trial.mcap"
        steps = {
            "encode": lambda: _encode_only(log),
            "write": lambda: write_trial_log(path, log),
            "read": lambda: read_trial_log(path),
        }
        if hasattr(mcap_log, "_foxglove_channels"):  # this version derives the Foxglove view
            steps["foxglove"] = lambda: _foxglove_only(log)
            results["foxglove"] = []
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
        "foxglove": "  of which Foxglove view (scenes+joints)",
    }
    for name, runs in results.items():
        wall = statistics.median(r[0] for r in runs) * 1e3
        cpu = statistics.median(r[1] for r in runs) * 1e3
        print(f"{labels[name]:34s} median wall {wall:7.1f} ms   cpu {cpu:7.1f} ms")
    print(f"file size: {size / 1e6:.2f} MB")


def _foxglove_only(log: TrialLog) -> None:
    ns = np.round(np.asarray(log.time_s) * 1e9).astype(np.int64)
    mcap_log._foxglove_channels(log, mcap_log._geometry_for(log, None), ns)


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
