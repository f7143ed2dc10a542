"""Whether Pinocchio's Python binding hands out *live views* of a ``pin.Data``'s buffers.

The compiled read-outs of the tick (:mod:`vhip_wbc.control._kernels_impl`:
``frame_readout_table``, ``kinematics_table``, ``observer_table``) take the numpy arrays
eigenpy returns for ``data.J``, ``data.Ag``, ``data.oMf[i]`` / ``data.oMi[i]`` (rotation,
translation), ``data.v[i]`` / ``data.a[i]`` (vector), ``data.com[0]`` and ``data.vcom[0]``
once, and read them every tick. That is right only if those arrays are views of the Data's
memory that follow every later computation (eigenpy 3 maps Eigen's storage; the buffers
are allocated with the Data and never moved). A binding that returned copies would leave the
tables reading the first tick's numbers forever, so this is checked once per process, at a
second state, on a model of its own, and the controller refuses to run if it fails.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

from vhip_wbc.exceptions import VhipWbcError


def _members(model: pin.Model, data: pin.Data) -> list[np.ndarray]:
    frame, joint = model.nframes - 1, model.njoints - 1
    return [data.J, data.Ag, data.oMf[frame].rotation, data.oMf[frame].translation, data.oMi[joint].rotation,
            data.oMi[joint].translation, data.v[joint].vector, data.a[joint].vector, data.com[0], data.vcom[0]]


def compute_random_state(model: pin.Model, data: pin.Data, seed: int) -> None:
    """Fill ``data`` at a random state (q, v, q̈ from ``seed``): the passes the tick runs
    (frames, joint Jacobians, centroidal map and its time variation, CoM and its velocity)."""
    rng = np.random.default_rng(seed)
    q = pin.integrate(model, pin.neutral(model), rng.normal(size=model.nv))
    v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data)
    pin.computeCentroidalMapTimeVariation(model, data, q, v)
    pin.centerOfMass(model, data, q, v, False)


@functools.cache
def data_views_are_live() -> bool:
    """True if arrays taken from a Data before a computation hold that computation's numbers
    afterwards (and they changed), for every member the compiled read-outs use."""
    model = pin.buildSampleModelHumanoid()
    data = model.createData()
    compute_random_state(model, data, 1)
    kept = _members(model, data)
    before = [k.copy() for k in kept]
    compute_random_state(model, data, 2)
    fresh = _members(model, data)
    return all(np.array_equal(k, f) and not np.array_equal(k, b) for k, f, b in zip(kept, fresh, before, strict=True))


def require_live_data_views() -> None:
    """Raise :class:`VhipWbcError` unless :func:`data_views_are_live` (checked once per process)."""
    if not data_views_are_live():
        raise VhipWbcError(
            f"the installed Pinocchio binding (pin {pin.__version__}) returns copies, not views, of a pin.Data's "
            "members (data.J, data.oMf[i].rotation, data.com[0], ...); vhip_wbc's compiled read-outs need views "
            "(eigenpy 3): install the pin version the project pins")
