"""The robot's drawable geometry, taken from a compiled MuJoCo model and stored in each log.

A trial log must replay on a machine without the robot's files (the MJCF of a converted
robot names its meshes by absolute path). So the writer stores what a viewer needs to
draw the robot, from the *compiled* model, as the MCAP attachment
:data:`GEOMETRY_ATTACHMENT` (a NumPy ``.npz``, no pickles): per geom its type, body,
size, pose in the body, colour (material resolved) and group; per mesh the compiled
vertices and triangles (``mesh_vert``/``mesh_face``, already in the geom's frame, as
MuJoCo draws them); the body names and the 1-dof joints' names and state addresses.

The Foxglove scene (:mod:`vhip_wbc.recording.foxglove_scene`) and the Rerun replay are
both drawn from a :class:`RobotGeometry`, so they show the same robot.
"""

from __future__ import annotations

import hashlib
import io
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

__all__ = ["GEOMETRY_ATTACHMENT", "GEOMETRY_MEDIA_TYPE", "RobotGeometry"]

GEOMETRY_ATTACHMENT = "vhip_wbc/robot_geometry.npz"
GEOMETRY_MEDIA_TYPE = "application/x-npz"
GEOMETRY_VERSION = 1
#: MuJoCo's viewer shows geom groups 0-2 by default; 3+ are conventionally collision-only.
VISIBLE_GROUPS = 3

# MuJoCo's mjtGeom values (stable across versions), so reading needs no mujoco import.
PLANE, HFIELD, SPHERE, CAPSULE, ELLIPSOID, CYLINDER, BOX, MESH = 0, 1, 2, 3, 4, 5, 6, 7
HINGE, SLIDE = 3, 2


@dataclass(frozen=True)
class RobotGeometry:
    """Geoms, meshes, bodies and 1-dof joints of a compiled model (index = MuJoCo id).

    geom_quat is w, x, y, z (MuJoCo order); geom_rgba in [0, 1]; geom_mesh is the mesh
    id of a mesh geom, else -1; mesh_vert (V, 3) float32 and mesh_face (F, 3) int32 are
    all meshes concatenated, mesh k being ``mesh_vert[mesh_vertadr[k]:][:mesh_vertnum[k]]``
    with face indices relative to its own first vertex.
    """

    body_names: np.ndarray
    geom_names: np.ndarray
    geom_type: np.ndarray
    geom_body: np.ndarray
    geom_size: np.ndarray
    geom_pos: np.ndarray
    geom_quat: np.ndarray
    geom_rgba: np.ndarray
    geom_group: np.ndarray
    geom_mesh: np.ndarray
    mesh_vertadr: np.ndarray
    mesh_vertnum: np.ndarray
    mesh_faceadr: np.ndarray
    mesh_facenum: np.ndarray
    mesh_vert: np.ndarray
    mesh_face: np.ndarray
    joint_names: np.ndarray
    joint_qposadr: np.ndarray
    joint_dofadr: np.ndarray

    @classmethod
    def from_model(cls, m: object) -> RobotGeometry:
        """Extract the geometry of a ``mujoco.MjModel``."""
        import mujoco

        def names(kind: object, count: int) -> np.ndarray:
            return np.array([mujoco.mj_id2name(m, kind, i) or "" for i in range(count)], dtype=str)

        matid = np.asarray(m.geom_matid)
        rgba = np.array(m.geom_rgba, dtype=np.float64)
        if m.nmat:
            has = matid >= 0
            rgba[has] = np.asarray(m.mat_rgba)[matid[has]]
        jtype = np.asarray(m.jnt_type)
        one_dof = np.flatnonzero((jtype == HINGE) | (jtype == SLIDE))
        geom_type = np.asarray(m.geom_type, dtype=np.int32)
        return cls(
            body_names=names(mujoco.mjtObj.mjOBJ_BODY, m.nbody),
            geom_names=names(mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
            geom_type=geom_type,
            geom_body=np.asarray(m.geom_bodyid, dtype=np.int32),
            geom_size=np.array(m.geom_size, dtype=np.float64),
            geom_pos=np.array(m.geom_pos, dtype=np.float64),
            geom_quat=np.array(m.geom_quat, dtype=np.float64),
            geom_rgba=np.clip(rgba, 0.0, 1.0),
            geom_group=np.asarray(m.geom_group, dtype=np.int32),
            geom_mesh=np.where(geom_type == MESH, np.asarray(m.geom_dataid), -1).astype(np.int32),
            mesh_vertadr=np.asarray(m.mesh_vertadr, dtype=np.int64),
            mesh_vertnum=np.asarray(m.mesh_vertnum, dtype=np.int64),
            mesh_faceadr=np.asarray(m.mesh_faceadr, dtype=np.int64),
            mesh_facenum=np.asarray(m.mesh_facenum, dtype=np.int64),
            mesh_vert=np.asarray(m.mesh_vert, dtype=np.float32).reshape(-1, 3),
            mesh_face=np.asarray(m.mesh_face, dtype=np.int32).reshape(-1, 3),
            joint_names=names(mujoco.mjtObj.mjOBJ_JOINT, m.njnt)[one_dof],
            joint_qposadr=np.asarray(m.jnt_qposadr, dtype=np.int64)[one_dof],
            joint_dofadr=np.asarray(m.jnt_dofadr, dtype=np.int64)[one_dof],
        )

    # ----------------------------------------------------------------------------------
    # Storage

    def to_bytes(self) -> bytes:
        """The ``.npz`` of every array (deflate-compressed, loadable without pickle)."""
        buf = io.BytesIO()
        arrays = {f.name: getattr(self, f.name) for f in fields(self)}
        np.savez_compressed(buf, version=np.int64(GEOMETRY_VERSION), **arrays)
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> RobotGeometry:
        """Inverse of :meth:`to_bytes`; ValueError if the data is not such an archive."""
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                version = int(z["version"])
                if version != GEOMETRY_VERSION:
                    raise ValueError(f"unknown robot geometry version {version}")
                values = {f.name: z[f.name] for f in fields(cls)}
        except (OSError, KeyError, EOFError) as exc:
            raise ValueError(f"unreadable robot geometry ({exc})") from None
        except Exception as exc:  # zipfile.BadZipFile, zlib.error, ...: corrupt archive
            if isinstance(exc, ValueError):
                raise
            raise ValueError(f"unreadable robot geometry ({type(exc).__name__}: {exc})") from None
        geo = cls(**values)
        geo._check()
        return geo

    def _check(self) -> None:
        g = len(self.geom_type)
        for name in ("geom_names", "geom_body", "geom_group", "geom_mesh"):
            if getattr(self, name).shape != (g,):
                raise ValueError(f"robot geometry: {name} has shape {getattr(self, name).shape}, expected ({g},)")
        for name, width in (("geom_size", 3), ("geom_pos", 3), ("geom_quat", 4), ("geom_rgba", 4)):
            if getattr(self, name).shape != (g, width):
                raise ValueError(f"robot geometry: {name} has shape {getattr(self, name).shape}")
        if g and (self.geom_body.min() < 0 or self.geom_body.max() >= len(self.body_names)):
            raise ValueError("robot geometry: geom_body out of range")
        nm = len(self.mesh_vertadr)
        if g and self.geom_mesh.max() >= nm:
            raise ValueError("robot geometry: geom_mesh out of range")
        if nm and (np.any(self.mesh_vertadr + self.mesh_vertnum > len(self.mesh_vert))
                   or np.any(self.mesh_faceadr + self.mesh_facenum > len(self.mesh_face))):
            raise ValueError("robot geometry: mesh ranges exceed the vertex or face arrays")

    @cached_property
    def _digest(self) -> str:
        return self._compute_digest()

    def digest(self) -> str:
        """SHA-256 over every array: a cache key for what is derived from the geometry."""
        return self._digest

    def _compute_digest(self) -> str:
        h = hashlib.sha256()
        for f in fields(self):
            a = np.ascontiguousarray(getattr(self, f.name))
            h.update(f.name.encode())
            h.update(str(a.dtype).encode() + str(a.shape).encode())
            h.update(a.tobytes())
        return h.hexdigest()

    # ----------------------------------------------------------------------------------
    # Queries

    @property
    def n_geoms(self) -> int:
        return len(self.geom_type)

    def mesh(self, mesh_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (V, 3) float32 and triangles (F, 3) int32 of one mesh."""
        v0, nv = int(self.mesh_vertadr[mesh_id]), int(self.mesh_vertnum[mesh_id])
        f0, nf = int(self.mesh_faceadr[mesh_id]), int(self.mesh_facenum[mesh_id])
        return self.mesh_vert[v0:v0 + nv], self.mesh_face[f0:f0 + nf]

    def visible(self, g: int) -> bool:
        """Drawn by the viewers: a visible group, not transparent, a type we can draw."""
        kind = int(self.geom_type[g])
        if kind == HFIELD or kind > MESH:
            return False
        if kind == MESH and int(self.geom_mesh[g]) < 0:
            return False
        return int(self.geom_group[g]) < VISIBLE_GROUPS and float(self.geom_rgba[g, 3]) > 0.0

    def geom_label(self, g: int) -> str:
        return str(self.geom_names[g]) or f"geom{g}"


def vertex_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3) of a triangle mesh (float32)."""
    v = np.asarray(verts, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    normals = np.zeros_like(v)
    if len(f):
        face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        for k in range(3):
            np.add.at(normals, f[:, k], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0)
    return normals.astype(np.float32)
