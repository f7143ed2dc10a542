"""Rerun replay of trial logs (issue 6): the robot posed every tick, the balance markers
and the time responses of thesis Fig. 5-3, several trials side by side.

Everything is built from the MCAP logs alone: the robot's MJCF text is in each log's
metadata and is compiled with ``mujoco.MjModel.from_xml_string`` (it references no
external files). Entities, per trial ``T`` (its label, e.g. ``default``):

``/T/floor``                  static thin box under the feet
``/T/robot/<body>``           Transform3D columns (world pose of the body every tick)
``/T/robot/<body>/<geom>``    static: the geom's pose in its body and one primitive
                              (Boxes3D, Ellipsoids3D, Capsules3D, Cylinders3D)
``/T/balance/com``            CoM (Points3D); ``icp``, ``icp_ref``, ``cop_desired``,
                              ``cop_measured`` on the floor
``/T/balance/support_polygon``  LineStrips3D, the closed polygon every tick
``/T/balance/pendulum``       LineStrips3D from the measured CoP to the CoM
``/T/balance/push``           Arrows3D ending at the push point, only while pushing
``/plots/<plot>/T``           Scalars: the rows of Fig. 5-3 (see :data:`PLOTS`), one
                              view per plot, every trial in it

All per-tick data goes in with one ``send_columns`` per entity on the ``sim_time``
timeline (a duration in seconds); nothing is logged per tick from Python (measured:
``log`` per frame costs ~4 ms, a column a fraction of that for the whole trial).
Colours follow the thesis (default black, vertical motion blue) adapted to the viewer's
dark background: default is drawn light grey.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from vhip_wbc.exceptions import LogFileError
from vhip_wbc.recording.mcap_log import TrialLog
from vhip_wbc.recording.trial_log import TrialInfo, joint_column, read_trial_recording, trial_info

__all__ = [
    "APPLICATION_ID",
    "PLOTS",
    "TIMELINE",
    "ReplayTrial",
    "build_blueprint",
    "build_replay",
    "load_replay_trials",
    "save_replay",
    "show_replay",
]

APPLICATION_ID = "vhip_wbc_replay"
TIMELINE = "sim_time"
PUSH_ARROW_M_PER_N = 1.0 / 400.0  # a 200 N push is drawn 0.5 m long
FLOOR_HALF_SIZE_M = (1.2, 0.8, 0.002)
FLOOR_RGBA = (70, 72, 78, 255)

#: (entity name, view title): the time-series rows of thesis Fig. 5-3 that we record.
PLOTS: tuple[tuple[str, str], ...] = (
    ("ldot_x", "l̇_x desired / achieved [N]"),
    ("ldot_z", "l̇_z desired / achieved [N]"),
    ("com_height", "CoM height z, z0, z_max [m]"),
    ("icp_error", "ICP error ξ_e,x [m]"),
    ("cop_x", "CoP x desired / measured [m]"),
    ("height_phase", "height-law phase (0 idle, 1 up, 2 down, 3 hold, 4 return); walking action "
                     "(0 default, 1 positive alignment, 2 prepare)"),
    ("tau_ankle_pitch", "ankle pitch τ (left) [N·m]"),
    ("tau_knee_pitch", "knee pitch τ (left) [N·m]"),
    ("tau_hip_pitch", "hip pitch τ (left) [N·m]"),
)

# Thesis colours: default black (light grey on the dark viewer), vertical motion blue.
_CONTROLLER_RGB = {"default": (225, 225, 225), "vertical_motion": (60, 130, 255)}
_OTHER_RGB = [(255, 160, 40), (80, 200, 120), (220, 80, 200)]
_MARKERS = {  # name: (radius m, rgb)
    "com": (0.04, (255, 210, 0)),
    "icp": (0.025, (230, 40, 40)),
    "icp_ref": (0.02, (255, 150, 150)),
    "cop_desired": (0.022, (40, 200, 80)),
    "cop_measured": (0.018, (0, 220, 220)),
}


@dataclass(frozen=True)
class ReplayTrial:
    """One log to replay: its entity root (a path component), data and metadata."""

    root: str
    log: TrialLog
    info: TrialInfo
    source: str


def _entity_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_\-]+", "_", text).strip("_") or "trial"


def load_replay_trials(paths: Sequence[Path]) -> list[ReplayTrial]:
    """Read the logs (LogFileError on a bad one) and give each a unique entity root.

    The root is the controller name; if that repeats, the normalized impulse is added,
    then an index.
    """
    if not paths:
        raise LogFileError("no log given")
    logs = [(str(p), read_trial_recording(Path(p))) for p in paths]
    infos = [trial_info(log, src) for src, log in logs]
    names = [_entity_name(i.label()) for i in infos]
    if len(set(names)) < len(names):
        names = [_entity_name(i.label(with_impulse=True).replace(".", "_")) for i in infos]
    seen: dict[str, int] = {}
    roots = []
    for n in names:
        k = seen.get(n, 0)
        seen[n] = k + 1
        roots.append(n if k == 0 else f"{n}_{k + 1}")
    return [ReplayTrial(r, log, info, src) for r, (src, log), info in zip(roots, logs, infos, strict=True)]


# --------------------------------------------------------------------------------------
# Colours


def trial_colors(trials: Sequence[ReplayTrial]) -> list[tuple[int, int, int]]:
    """One colour per trial: by controller, lighter for a repeated controller."""
    out = []
    count: dict[str, int] = {}
    other = 0
    for t in trials:
        c = t.info.controller
        base = _CONTROLLER_RGB.get(c)
        if base is None:
            base = _OTHER_RGB[other % len(_OTHER_RGB)]
            other += 1
        k = count.get(c, 0)
        count[c] = k + 1
        f = 1.0 - 0.35 * min(k, 2) / 2  # repeated controller: darker shade
        out.append(tuple(int(v * f) for v in base))
    return out


def _dim(rgb: tuple[int, int, int], f: float = 0.55) -> tuple[int, int, int]:
    return tuple(int(v * f) for v in rgb)  # type: ignore[return-value]


# --------------------------------------------------------------------------------------
# Static geometry


def _geom_rgba(m: mujoco.MjModel, g: int) -> np.ndarray:
    mat = int(m.geom_matid[g])
    rgba = m.mat_rgba[mat] if mat >= 0 else m.geom_rgba[g]
    return np.clip(np.round(np.asarray(rgba) * 255), 0, 255).astype(np.uint8)


def _primitive(m: mujoco.MjModel, g: int) -> object | None:
    """The Rerun archetype of geom ``g`` in its own frame, or None (unsupported type)."""
    gt = mujoco.mjtGeom
    kind = int(m.geom_type[g])
    size = np.asarray(m.geom_size[g], dtype=float)
    rgba = _geom_rgba(m, g)
    if kind == gt.mjGEOM_PLANE:
        rgba = np.array(FLOOR_RGBA, dtype=np.uint8)
    color = [rgba]
    solid = rr.components.FillMode.Solid
    if kind == gt.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color, fill_mode=solid)
    if kind == gt.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=color, fill_mode=solid)
    if kind == gt.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=color, fill_mode=solid)
    if kind == gt.mjGEOM_CAPSULE:  # MuJoCo: centred, half-length size[1]; Rerun: from 0 along +z
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]],
                             translations=[[0.0, 0.0, -size[1]]], colors=color)
    if kind == gt.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=color,
                              fill_mode=solid)
    if kind == gt.mjGEOM_PLANE:
        hx = size[0] if size[0] > 0 else FLOOR_HALF_SIZE_M[0]
        hy = size[1] if size[1] > 0 else FLOOR_HALF_SIZE_M[1]
        return rr.Boxes3D(half_sizes=[[hx, hy, FLOOR_HALF_SIZE_M[2]]],
                          centers=[[0.0, 0.0, -FLOOR_HALF_SIZE_M[2]]], colors=color,
                          fill_mode=solid)
    return None


def compile_mjcf(trial: ReplayTrial) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_string(trial.info.mjcf)
    except Exception as exc:  # noqa: BLE001 - MuJoCo raises ValueError with its message
        raise LogFileError(f"the robot MJCF in the log does not compile ({exc})",
                           source=trial.source) from None


def log_static_geometry(rec: rr.RecordingStream, trial: ReplayTrial, m: mujoco.MjModel) -> int:
    """Log every geom once under its body; returns the number of geoms logged."""
    root = trial.root
    logged = 0
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        prim = _primitive(m, g)
        if prim is None:
            continue
        gname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        if body == 0:  # world geoms (the floor): fixed, directly under the trial root
            path = f"/{root}/floor" if int(m.geom_type[g]) == mujoco.mjtGeom.mjGEOM_PLANE \
                else f"/{root}/world/{_entity_name(gname)}"
            pose = _local_pose(m, g)
            pose = rr.Transform3D(translation=[0.0, 0.0, 0.0]) if path.endswith("/floor") else pose
        else:
            bname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body) or f"body{body}"
            path = f"/{root}/robot/{_entity_name(bname)}/{_entity_name(gname)}"
            pose = _local_pose(m, g)
        rec.log(path, pose, prim, static=True)
        logged += 1
    return logged


def _local_pose(m: mujoco.MjModel, g: int) -> rr.Transform3D:
    w, x, y, z = (float(v) for v in m.geom_quat[g])
    return rr.Transform3D(translation=m.geom_pos[g].astype(float),
                          quaternion=rr.Quaternion(xyzw=[x, y, z, w]))


# --------------------------------------------------------------------------------------
# Per-tick columns


def _time(trial: ReplayTrial) -> list[rr.TimeColumn]:
    return [rr.TimeColumn(TIMELINE, duration=np.asarray(trial.log.time_s, dtype=np.float64))]


def log_body_transforms(rec: rr.RecordingStream, trial: ReplayTrial) -> int:
    """One Transform3D column per body; returns the number of bodies."""
    idx = _time(trial)
    for name, (pos, quat_wxyz) in trial.log.body_poses.items():
        xyzw = np.ascontiguousarray(np.asarray(quat_wxyz)[:, [1, 2, 3, 0]])
        rec.send_columns(
            f"/{trial.root}/robot/{_entity_name(name)}",
            indexes=idx,
            columns=rr.Transform3D.columns(translation=np.asarray(pos), quaternion=xyzw),
        )
    return len(trial.log.body_poses)


def _on_floor(xy: np.ndarray, z: float = 0.003) -> np.ndarray:
    out = np.empty((len(xy), 3))
    out[:, :2] = xy
    out[:, 2] = z
    return out


def log_balance_markers(rec: rr.RecordingStream, trial: ReplayTrial) -> None:
    """CoM, ICP, ICP reference, CoPs, support polygon, pendulum line and push arrow."""
    ch = trial.log.channels
    base = f"/{trial.root}/balance"
    idx = _time(trial)
    points = {
        "com": np.asarray(ch["/com"]["position"], dtype=float),
        "icp": _on_floor(ch["/icp"]["position"]),
        "icp_ref": _on_floor(ch["/icp"]["reference"]),
        "cop_desired": _on_floor(ch["/cop"]["desired"], 0.004),
        "cop_measured": _on_floor(ch["/cop"]["measured"], 0.005),
    }
    for name, pos in points.items():
        radius, rgb = _MARKERS[name]
        rec.log(f"{base}/{name}", rr.Points3D.from_fields(radii=[radius], colors=[rgb]),
                static=True)
        rec.send_columns(f"{base}/{name}", indexes=idx, columns=rr.Points3D.columns(positions=pos))

    verts = np.asarray(ch["/polygon"]["vertices"], dtype=float)  # (N, P, 2), closed, padded
    poly = np.zeros((*verts.shape[:2], 3))
    poly[..., :2] = verts
    poly[..., 2] = 0.002
    rec.log(f"{base}/support_polygon",
            rr.LineStrips3D.from_fields(radii=[0.004], colors=[(255, 255, 255)]), static=True)
    rec.send_columns(f"{base}/support_polygon", indexes=idx,
                     columns=rr.LineStrips3D.columns(strips=poly))

    pend = np.stack([points["cop_measured"], points["com"]], axis=1)  # (N, 2, 3)
    rec.log(f"{base}/pendulum",
            rr.LineStrips3D.from_fields(radii=[0.006], colors=[(255, 210, 0)]), static=True)
    rec.send_columns(f"{base}/pendulum", indexes=idx, columns=rr.LineStrips3D.columns(strips=pend))

    force = np.asarray(ch["/push"]["force"], dtype=float)
    point = np.asarray(ch["/push"]["point"], dtype=float)
    active = np.linalg.norm(force, axis=1) > 0.0
    vec = force[active] * PUSH_ARROW_M_PER_N
    rec.log(f"{base}/push", rr.Arrows3D.from_fields(radii=[0.015], colors=[(255, 60, 200)]),
            static=True)
    rec.send_columns(
        f"{base}/push", indexes=idx,
        columns=rr.Arrows3D.columns(origins=point[active] - vec, vectors=vec).partition(
            active.astype(np.int64)),
    )


def plot_series(trial: ReplayTrial) -> dict[str, tuple[list[str], np.ndarray]]:
    """plot name → (series names, (N, k) values): the rows of Fig. 5-3 for one trial."""
    ch = trial.log.channels
    n = trial.log.n_ticks
    mom = ch["/momentum"]
    com_z = np.asarray(ch["/com"]["position"])[:, 2]
    icp_e = np.asarray(ch["/icp"]["position"])[:, 0] - np.asarray(ch["/icp"]["reference"])[:, 0]
    cols = {
        "ldot_x": (["desired", "achieved"], np.column_stack(
            [mom["ldot_desired"][:, 0], mom["ldot_achieved"][:, 0]])),
        "ldot_z": (["desired", "achieved"], np.column_stack(
            [mom["ldot_desired"][:, 2], mom["ldot_achieved"][:, 2]])),
        "com_height": (["z", "z0", "z_max"], np.column_stack(
            [com_z, np.full(n, trial.info.z0_m), np.full(n, trial.info.z_max_m)])),
        "icp_error": (["ξ_e,x"], icp_e[:, None]),
        "cop_x": (["desired", "measured"], np.column_stack(
            [ch["/cop"]["desired"][:, 0], ch["/cop"]["measured"][:, 0]])),
        "height_phase": (["phase"], np.asarray(ch["/height"]["phase"], dtype=float)[:, None]),
    }
    if "/walking" in ch and "action" in ch["/walking"]:  # walking logs: the 6-2-3 action chosen
        cols["height_phase"] = (["phase", "action"], np.column_stack(
            [np.asarray(ch["/walking"]["height_phase"], dtype=float),
             np.asarray(ch["/walking"]["action"], dtype=float)]))
    for joint in ("ankle_pitch", "knee_pitch", "hip_pitch"):
        name = _find_joint(trial, joint)
        if name is not None:
            cols[f"tau_{joint}"] = (["applied"], joint_column(trial.log, name)[:, None])
    return cols


def _find_joint(trial: ReplayTrial, suffix: str) -> str | None:
    names = trial.info.joint_names
    for prefer in (f"left_{suffix}", f"l_{suffix}"):
        if prefer in names:
            return prefer
    return next((j for j in names if j.endswith(suffix)), None)


def log_time_series(rec: rr.RecordingStream, trial: ReplayTrial, rgb: tuple[int, int, int]) -> int:
    """One Scalars column per plot; returns the number of plots logged."""
    idx = _time(trial)
    label = trial.root
    series = plot_series(trial)
    for plot, (names, values) in series.items():
        path = f"/plots/{plot}/{trial.root}"
        k = values.shape[1]
        colors = [rgb] if k == 1 else [_dim(rgb), rgb] + [_dim(rgb, 0.35)] * (k - 2)
        if plot == "com_height":
            colors = [rgb, _dim(rgb, 0.5), _dim(rgb, 0.5)]
        rec.log(path, rr.SeriesLines(names=[f"{label} {s}" for s in names], colors=colors),
                static=True)
        rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(
            scalars=np.ascontiguousarray(values, dtype=np.float64)).partition(
                np.full(len(values), k, dtype=np.int64)))
    return len(series)


# --------------------------------------------------------------------------------------
# Assembly


def build_blueprint(trials: Sequence[ReplayTrial]) -> rrb.Blueprint:
    """3D views side by side on top (one per trial), the Fig. 5-3 plots in a grid below."""
    views3d = [
        rrb.Spatial3DView(
            origin=f"/{t.root}", name=f"{t.info.label(with_impulse=True)} ({t.root})",
            eye_controls=rrb.EyeControls3D(position=[1.6, -2.0, 1.4], look_target=[0.05, 0.0, 0.62],
                                           eye_up=[0.0, 0.0, 1.0]),
        )
        for t in trials
    ]
    # One legend (on the first plot) is enough: colour = trial, dim shade = desired/reference.
    plots = [
        rrb.TimeSeriesView(origin=f"/plots/{p}", name=title,
                           plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightBottom,
                                                      visible=k == 0))
        for k, (p, title) in enumerate(PLOTS)
    ]
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(*views3d),
            rrb.Grid(*plots, grid_columns=3),
            row_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def build_replay(trials: Sequence[ReplayTrial], *, recording_id: str | None = None
                 ) -> tuple[rr.RecordingStream, rrb.Blueprint]:
    """A buffered Rerun recording of the trials (no sink yet) and its blueprint."""
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, send_properties=False)
    for trial, rgb in zip(trials, trial_colors(trials), strict=True):
        m = compile_mjcf(trial)
        log_static_geometry(rec, trial, m)
        log_body_transforms(rec, trial)
        log_balance_markers(rec, trial)
        log_time_series(rec, trial, rgb)
    return rec, build_blueprint(trials)


def save_replay(paths: Sequence[Path], out: Path) -> Path:
    """Build the replay of the logs at ``paths`` and write it to ``out`` (.rrd); no viewer."""
    trials = load_replay_trials(paths)
    rec, blueprint = build_replay(trials, recording_id=_recording_id(trials))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    rec.save(tmp, default_blueprint=blueprint)
    rec.flush()
    rec.disconnect()
    tmp.replace(out)
    return out


def show_replay(paths: Sequence[Path]) -> None:
    """Build the replay and open it in a Rerun viewer (spawned, detached)."""
    trials = load_replay_trials(paths)
    rec, blueprint = build_replay(trials, recording_id=_recording_id(trials))
    rec.spawn(default_blueprint=blueprint)
    rec.flush()


def _recording_id(trials: Sequence[ReplayTrial]) -> str:
    import hashlib

    h = hashlib.sha256("\n".join(t.source for t in trials).encode()).hexdigest()[:16]
    return f"replay-{h}"
