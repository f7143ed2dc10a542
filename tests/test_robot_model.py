"""MuJoCo and Pinocchio built from one MJCF agree on the rigid-body dynamics (≤ 1e-9 relative).

Conventions (see vhip_wbc/robot/model.py): qvel_mj = T v_pin, T = blockdiag(R, I3, I).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from vhip_wbc.robot import load_description, load_robot
from vhip_wbc.robot.model import quat_wxyz_to_matrix

ROBOTS = ["valkyrie_scale", "atlas_scale"]
N_STATES = 4
REL_TOL = 1e-9


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1.0))


def random_state(robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A MuJoCo (qpos, qvel): joints uniform in their ranges, random base pose and velocity."""
    m = robot.mj_model
    qpos = m.qpos0.copy()
    qpos[:3] = rng.uniform(-1.0, 1.0, 3) + (0.0, 0.0, 1.0)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    for k, name in enumerate(robot.joint_names):
        lo, hi = m.jnt_range[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]
        qpos[robot.mj_qpos_index[k]] = rng.uniform(lo, hi)
    qvel = rng.normal(scale=1.0, size=m.nv)
    return qpos, qvel


def transform(robot, qpos: np.ndarray) -> np.ndarray:
    """T with qvel_mj = T v_pin (Pinocchio columns, MuJoCo rows)."""
    t = np.zeros((robot.nv, robot.nv))
    t[:3, :3] = quat_wxyz_to_matrix(qpos[3:7])
    t[3:6, 3:6] = np.eye(3)
    t[robot.mj_dof_index, 6 + np.arange(robot.n_joints)] = 1.0
    return t


def states(robot_name: str):
    robot = load_robot(robot_name)
    rng = np.random.default_rng(7)
    for _ in range(N_STATES):
        qpos, qvel = random_state(robot, rng)
        d = mujoco.MjData(robot.mj_model)
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        mujoco.mj_forward(robot.mj_model, d)
        mujoco.mj_subtreeVel(robot.mj_model, d)
        yield robot, d, robot.q_pin(qpos), robot.v_pin(qpos, qvel)


@pytest.mark.parametrize("name", ROBOTS)
def test_state_conversions_round_trip(name):
    for robot, d, q, v in states(name):
        assert np.allclose(robot.qpos_mj(q), d.qpos, atol=1e-15)
        assert np.allclose(robot.qvel_mj(q, v), d.qvel, atol=1e-14)
        assert np.allclose(transform(robot, d.qpos) @ v, d.qvel, atol=1e-14)


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_and_com_agree(name):
    for robot, d, q, _ in states(name):
        pm, pd = robot.pin_model, robot.pin_model.createData()
        assert abs(pin.computeTotalMass(pm) - robot.mj_model.body_subtreemass[1]) < 1e-12
        com = pin.centerOfMass(pm, pd, q)
        assert rel_err(com, d.subtree_com[1]) < REL_TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_agrees(name):
    for robot, d, q, _ in states(name):
        m_mj = np.zeros((robot.nv, robot.nv))
        mujoco.mj_fullM(robot.mj_model, d, m_mj)
        t = transform(robot, d.qpos)
        pd = robot.pin_model.createData()
        m_pin = pin.crba(robot.pin_model, pd, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        assert rel_err(t.T @ m_mj @ t, m_pin) < REL_TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_bias_forces_agree(name):
    """qacc_mj = T v̇ + Ṫ v, so h_pin = Tᵀ (qfrc_bias + M_mj Ṫ v) with Ṫ v = [R (ω × v_b); 0]."""
    for robot, d, q, v in states(name):
        m_mj = np.zeros((robot.nv, robot.nv))
        mujoco.mj_fullM(robot.mj_model, d, m_mj)
        t = transform(robot, d.qpos)
        rot = t[:3, :3]
        tdot_v = np.zeros(robot.nv)
        tdot_v[:3] = rot @ np.cross(v[3:6], v[:3])
        h_pin = pin.rnea(robot.pin_model, robot.pin_model.createData(), q, v, np.zeros(robot.nv))
        h_from_mj = t.T @ (d.qfrc_bias + m_mj @ tdot_v)
        assert rel_err(h_from_mj, h_pin) < REL_TOL
        # without the Ṫ v term the base rows disagree whenever the pelvis turns and moves
        assert rel_err(t.T @ d.qfrc_bias, h_pin) > 1e-6


@pytest.mark.parametrize("name", ROBOTS)
def test_centroidal_momentum_agrees(name):
    for robot, d, q, v in states(name):
        pd = robot.pin_model.createData()
        pin.computeCentroidalMap(robot.pin_model, pd, q)
        h_pin = pd.Ag @ v
        mass = robot.mj_model.body_subtreemass[1]
        h_mj = np.r_[mass * d.subtree_linvel[1], d.subtree_angmom[1]]
        assert rel_err(h_pin, h_mj) < REL_TOL


def centroidal_map(robot, q: np.ndarray) -> np.ndarray:
    pd = robot.pin_model.createData()
    return pin.computeCentroidalMap(robot.pin_model, pd, q).copy()


def momentum_derivative(robot, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
    """Central difference of A(q(t)) v along q(t) = q ⊕ t v."""
    pm = robot.pin_model
    plus = centroidal_map(robot, pin.integrate(pm, q, h * v)) @ v
    minus = centroidal_map(robot, pin.integrate(pm, q, -h * v)) @ v
    return (plus - minus) / (2 * h)


@pytest.mark.parametrize("name", ROBOTS)
def test_centroidal_map_time_variation(name):
    """Ȧq̇ = d/dt (A(q(t)) v) at constant v, by Richardson-extrapolated central differences."""
    for robot, _, q, v in states(name):
        pm = robot.pin_model
        pd = pm.createData()
        returned = pin.computeCentroidalMapTimeVariation(pm, pd, q, v)
        a_dot_v = pd.dAg @ v
        assert np.allclose(returned, pd.dAg)  # the trap: the call returns dAg, not Ag
        assert rel_err(pd.Ag, centroidal_map(robot, q)) < REL_TOL

        h = 1e-3
        fd = (4 * momentum_derivative(robot, q, v, h) - momentum_derivative(robot, q, v, 2 * h)) / 3
        assert rel_err(a_dot_v, fd) < REL_TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_momentum_rate_matches_mujoco_forward_dynamics(name):
    """In flight (no contact) A v̇ + Ȧ v = [m g; 0] whatever the joint torques and damping."""
    robot = load_robot(name)
    m = robot.mj_model
    rng = np.random.default_rng(3)
    for _ in range(N_STATES):
        qpos, qvel = random_state(robot, rng)
        qpos[2] = 10.0  # far above the floor
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.ctrl[:] = rng.uniform(-0.5, 0.5, m.nu) * m.actuator_ctrlrange[:, 1]
        mujoco.mj_forward(m, d)
        assert d.ncon == 0
        q, v = robot.q_pin(qpos), robot.v_pin(qpos, qvel)
        t = transform(robot, qpos)
        tdot_v = np.zeros(robot.nv)
        tdot_v[:3] = t[:3, :3] @ np.cross(v[3:6], v[:3])
        v_dot = np.linalg.solve(t, d.qacc - tdot_v)
        pd = robot.pin_model.createData()
        pin.computeCentroidalMapTimeVariation(robot.pin_model, pd, q, v)
        rate = pd.Ag @ v_dot + pd.dAg @ v
        expected = np.r_[robot.total_mass_kg * m.opt.gravity, np.zeros(3)]
        assert rel_err(rate, expected) < 1e-8


@pytest.mark.parametrize("name", ROBOTS)
def test_foot_jacobians_agree(name):
    for robot, d, q, _ in states(name):
        pm = robot.pin_model
        pd = pm.createData()
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        t = transform(robot, d.qpos)
        desc = robot.description
        pairs = [
            (robot.left_foot_frame, robot.mj_foot_body_ids[0], None),
            (robot.right_foot_frame, robot.mj_foot_body_ids[1], None),
            (pm.getFrameId(desc.left_foot.sole_site), None, desc.left_foot.sole_site),
            (pm.getFrameId(desc.right_foot.sole_site), None, desc.right_foot.sole_site),
            (robot.push_frame, None, desc.push_site),
        ]
        for frame, body, site in pairs:
            jacp = np.zeros((3, robot.nv))
            jacr = np.zeros((3, robot.nv))
            if body is not None:
                mujoco.mj_jacBody(robot.mj_model, d, jacp, jacr, body)
                pos = d.xpos[body]
            else:
                sid = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_SITE, site)
                mujoco.mj_jacSite(robot.mj_model, d, jacp, jacr, sid)
                pos = d.site_xpos[sid]
            j_pin = pin.getFrameJacobian(pm, pd, frame, pin.LOCAL_WORLD_ALIGNED)
            assert rel_err(pd.oMf[frame].translation, pos) < REL_TOL
            assert rel_err(np.vstack([jacp, jacr]) @ t, j_pin) < REL_TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_standing_state(name):
    robot = load_robot(name)
    desc = robot.description
    qpos, qvel = robot.standing_state()
    assert np.all(qvel == 0.0)
    assert np.allclose(qpos[3:7], (1, 0, 0, 0))
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    com = d.subtree_com[1]
    assert abs(com[2] - desc.z0_m) < 1e-3
    soles = np.array([d.site(f.sole_site).xpos for f in (desc.left_foot, desc.right_foot)])
    assert np.all(np.abs(com[:2] - soles.mean(axis=0)[:2]) < 2e-3)
    assert np.allclose(soles[:, 2], 0.0, atol=1e-4)
    assert 0.22 < abs(soles[0, 1] - soles[1, 1]) < 0.30  # stance width
    for body, geoms, foot in zip(robot.mj_foot_body_ids, robot.mj_foot_geom_ids, desc.feet,
                                 strict=True):
        assert np.allclose(d.xmat[body].reshape(3, 3), np.eye(3), atol=1e-9)  # feet flat
        bottoms = d.geom_xpos[geoms, 2] - m.geom_size[geoms, 0]
        assert np.all(np.abs(bottoms) <= 1e-4)
        # contact points of the description are where the spheres touch the floor
        points = d.xpos[body] + foot.contact_points_in_foot_m @ d.xmat[body].reshape(3, 3).T
        assert np.allclose(points[:, 2], bottoms, atol=1e-12)
    # the pelvis is level, the feet parallel
    assert np.allclose(d.xmat[1].reshape(3, 3), np.eye(3), atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matches_description(name):
    robot = load_robot(name)
    desc = load_description(name)
    assert abs(robot.total_mass_kg - desc.mass_kg) <= 0.005 * desc.mass_kg
    assert abs(sum(robot.mj_model.body_mass) - robot.total_mass_kg) < 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_index_maps(name):
    robot = load_robot(name)
    m, pm = robot.mj_model, robot.pin_model
    assert robot.nq == 7 + robot.n_joints and robot.nv == 6 + robot.n_joints
    assert robot.n_joints == m.nu == len(robot.joint_names)
    for k, name_k in enumerate(robot.joint_names):
        jid = pm.getJointId(name_k)
        assert pm.joints[jid].idx_v == 6 + k
        mj_jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name_k)
        assert robot.mj_qpos_index[k] == m.jnt_qposadr[mj_jid]
        assert m.actuator_trnid[robot.ctrl_index[k], 0] == mj_jid
        assert robot.torque_limit_nm[k] == m.actuator_ctrlrange[robot.ctrl_index[k], 1]
        assert robot.joint_damping[k] == pytest.approx(pm.damping[6 + k])
        assert m.dof_armature[robot.mj_dof_index[k]] == pytest.approx(pm.armature[6 + k])
    spine = [robot.joint_names[i - 6] for i in robot.spine_v_index]
    assert spine == list(robot.description.spine_joints)
    assert load_robot(name) is robot  # cached


@pytest.mark.parametrize("name", ROBOTS)
def test_contacts_only_at_the_foot_spheres_and_floor(name):
    """Collision filter: spheres and body geoms hit the floor; no self-collision."""
    robot = load_robot(name)
    m = robot.mj_model
    spheres = set(np.concatenate(robot.mj_foot_geom_ids).tolist())
    (floor,) = robot.mj_ground_geom_ids  # the world body's one geom, the plane "floor"
    assert m.geom(int(floor)).name == "floor" and m.geom_bodyid[floor] == 0
    assert robot.contact_points_per_foot == (4, 4) and robot.n_contact_points == 8
    for g in range(m.ngeom):
        if g == floor:
            continue
        with_floor = bool(m.geom_contype[g] & m.geom_conaffinity[floor])
        visual = m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
        assert with_floor or visual
        assert m.geom_conaffinity[g] == 0  # nothing collides with a body geom but the floor
        if g in spheres:
            assert m.geom_size[g, 0] == pytest.approx(0.005)
            assert m.geom_friction[g, 0] == pytest.approx(1.0)
    foot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in robot.mj_foot_body_ids]
    colliding = [g for g in foot_geoms if m.geom_contype[g]]
    assert sorted(colliding) == sorted(spheres)


def com_above_soles(robot, q: np.ndarray) -> np.ndarray:
    """CoM minus the midpoint of the two sole sites (Pinocchio)."""
    pm = robot.pin_model
    pd = pm.createData()
    com = pin.centerOfMass(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    desc = robot.description
    feet = (desc.left_foot, desc.right_foot)
    soles = [pd.oMf[pm.getFrameId(f.sole_site)].translation for f in feet]
    return com - np.mean(soles, axis=0)


def raised_posture(robot, height_m: float) -> np.ndarray:
    """Pinocchio q with the CoM at ``height_m`` above the soles and over their midpoint.

    Feet and pelvis keep their orientation (ankle pitch = -(hip pitch + knee)), the feet
    keep their places relative to each other; Newton on (hip pitch, knee) of both legs.
    """
    qpos, _ = robot.standing_state()
    q = robot.q_pin(qpos)
    index = {n: 7 + k for k, n in enumerate(robot.joint_names)}

    def with_legs(x: np.ndarray) -> np.ndarray:
        qx = q.copy()
        for side in ("left", "right"):
            qx[index[f"{side}_hip_pitch"]] = x[0]
            qx[index[f"{side}_knee_pitch"]] = x[1]
            qx[index[f"{side}_ankle_pitch"]] = -(x[0] + x[1])
        return qx

    def residual(x: np.ndarray) -> np.ndarray:
        r = com_above_soles(robot, with_legs(x))
        return np.array([r[0], r[2] - height_m])

    x = np.array([q[index["left_hip_pitch"]], q[index["left_knee_pitch"]]])
    for _ in range(30):
        r = residual(x)
        if np.max(np.abs(r)) < 1e-10:
            break
        jac = np.column_stack([(residual(x + dx) - r) / 1e-7 for dx in np.eye(2) * 1e-7])
        x = x - np.linalg.solve(jac, r)
    assert np.max(np.abs(residual(x))) < 1e-9
    return with_legs(x)


@pytest.mark.parametrize("name", ROBOTS)
def test_height_range_reachable_without_straight_knees(name):
    """z_max is reachable with ≥ 15° knee bend, z_min within the joint ranges."""
    robot = load_robot(name)
    desc = robot.description
    knee = 7 + robot.joint_names.index("left_knee_pitch")
    q0 = robot.q_pin(robot.standing_state()[0])
    assert com_above_soles(robot, q0)[2] == pytest.approx(desc.z0_m, abs=1e-6)
    q_max = raised_posture(robot, desc.z_max_m)
    assert q_max[knee] >= np.radians(15.0)
    assert q_max[knee] < q0[knee]
    for q in (q_max, raised_posture(robot, desc.z_min_m)):
        assert np.all(q[7:] >= robot.pin_model.lowerPositionLimit[7:])
        assert np.all(q[7:] <= robot.pin_model.upperPositionLimit[7:])


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("height", ["z_min_m", "z0_m", "z_max_m"])
def test_standing_torques_within_limits(name, height):
    """Static stance: gravity carried by the contact points, joint torques within limits."""
    robot = load_robot(name)
    pm = robot.pin_model
    q = raised_posture(robot, getattr(robot.description, height))
    pd = pm.createData()
    g = pin.computeGeneralizedGravity(pm, pd, q)
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    jac_rows = []
    for frame, foot in zip((robot.left_foot_frame, robot.right_foot_frame),
                           robot.description.feet, strict=True):
        j6 = pin.getFrameJacobian(pm, pd, frame, pin.LOCAL_WORLD_ALIGNED)
        rot = pd.oMf[frame].rotation
        for p in foot.contact_points_in_foot_m:
            r = rot @ p
            jac_rows.append(j6[:3] - np.cross(r, j6[3:].T).T)  # J_point = J_lin - [r]x J_ang
    jc = np.vstack(jac_rows)  # (24, nv)
    forces = np.linalg.lstsq(jc[:, :6].T, g[:6], rcond=None)[0]
    assert np.allclose(jc[:, :6].T @ forces, g[:6], atol=1e-8)
    assert np.all(forces.reshape(-1, 3)[:, 2] > 0)  # every point pushes on the floor
    tau = g[6:] - jc[:, 6:].T @ forces
    assert np.all(np.abs(tau) < 0.8 * robot.torque_limit_nm)
