"""URDF robots (talos, g1 from example-robot-data): conversion, equivalence, standing, errors.

The MuJoCo ↔ Pinocchio equivalence tests of tests/test_robot_model.py run here on the
converted robots (their joint orders differ: Talos's MuJoCo order puts the legs last,
Pinocchio's MJCF parser follows the same tree; every map goes by name).
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import test_robot_model as base
import yaml

from vhip_wbc import paths
from vhip_wbc.cli import main
from vhip_wbc.exceptions import RobotError
from vhip_wbc.robot import load_description, load_robot
from vhip_wbc.robot.urdf_import import cache_dir, share_dir, urdf_path

ROBOTS = ["talos", "g1"]
URDF_TOL = 1e-6  # converted MJCF vs the URDF (6 significant digits written)
# (hip pitch, knee, ankle pitch) per side; knee flexion positive
LEGS = {
    "talos": {s: (f"leg_{s}_3_joint", f"leg_{s}_4_joint", f"leg_{s}_5_joint")
              for s in ("left", "right")},
    "g1": {s: (f"{s}_hip_pitch_joint", f"{s}_knee_joint", f"{s}_ankle_pitch_joint")
           for s in ("left", "right")},
}

EQUIVALENCE = [
    base.test_state_conversions_round_trip,
    base.test_mass_and_com_agree,
    base.test_mass_matrix_agrees,
    base.test_bias_forces_agree,
    base.test_centroidal_momentum_agrees,
    base.test_centroidal_map_time_variation,
    base.test_momentum_rate_matches_mujoco_forward_dynamics,
    base.test_foot_jacobians_agree,
    base.test_mass_matches_description,
    base.test_index_maps,
    base.test_contacts_only_at_the_foot_spheres_and_floor,
]


@pytest.mark.parametrize("check", EQUIVALENCE, ids=lambda f: f.__name__[5:])
@pytest.mark.parametrize("name", ROBOTS)
def test_mujoco_pinocchio_equivalence(name, check):
    check(name)


@pytest.mark.parametrize("name", ROBOTS)
def test_converted_model_equals_the_urdf_read_by_pinocchio(name):
    """Mass matrix, gravity, CoM, centroidal map and foot placements of the converted MJCF
    equal those of Pinocchio's own URDF model (locked joints removed at 0 rad), joints
    mapped by name: Pinocchio's URDF order for Talos starts with the legs, the MJCF's
    (MuJoCo's and Pinocchio's) with the torso. Tolerance 1e-6: MuJoCo's MJCF writer keeps
    6 significant digits of the inertials (Talos: 90.27217 kg written for 90.272192 kg)."""
    robot = load_robot(name)
    desc = robot.description
    full = pin.buildModelFromUrdf(str(urdf_path(_conversion(desc))), pin.JointModelFreeFlyer())
    locked = [full.getJointId(j) for j in desc.urdf.locked_joints]
    ref = pin.buildReducedModel(full, locked, pin.neutral(full))
    ref_names = [ref.names[j] for j in range(2, ref.njoints)]
    assert sorted(ref_names) == sorted(robot.joint_names)
    if name == "talos":
        assert ref_names != list(robot.joint_names)
        assert ref_names[0] == "leg_left_1_joint" and robot.joint_names[0] == "torso_1_joint"
    perm = np.array([6 + robot.joint_names.index(n) for n in ref_names])  # ref v -> ours
    pm = robot.pin_model
    for _, _, q, v in base.states(name):
        q_ref = np.r_[q[:7], q[1 + perm]]
        v_ref = np.r_[v[:6], v[perm]]
        idx = np.r_[0:6, perm]
        pd, rd = pm.createData(), ref.createData()
        m_ours = pin.crba(pm, pd, q)
        m_ref = pin.crba(ref, rd, q_ref)
        m_ours = np.triu(m_ours) + np.triu(m_ours, 1).T
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        assert base.rel_err(m_ours[np.ix_(idx, idx)], m_ref) < URDF_TOL
        g_ours = pin.computeGeneralizedGravity(pm, pd, q)
        assert base.rel_err(g_ours[idx], pin.computeGeneralizedGravity(ref, rd, q_ref)) < URDF_TOL
        assert base.rel_err(pin.centerOfMass(pm, pd, q), pin.centerOfMass(ref, rd, q_ref)) < URDF_TOL
        a_ours = pin.computeCentroidalMap(pm, pd, q)
        a_ref = pin.computeCentroidalMap(ref, rd, q_ref)
        assert base.rel_err(a_ours @ v, a_ref @ v_ref) < URDF_TOL
        pin.framesForwardKinematics(pm, pd, q)
        pin.framesForwardKinematics(ref, rd, q_ref)
        for foot in (desc.left_foot.body, desc.right_foot.body):
            ours = pd.oMf[pm.getFrameId(foot, pin.FrameType.BODY)]
            theirs = rd.oMf[ref.getFrameId(foot)]
            assert np.allclose(ours.homogeneous, theirs.homogeneous, atol=1e-9)


def urdf_joints(name: str) -> dict[str, ET.Element]:
    desc = load_description(name)
    root = ET.parse(urdf_path(_conversion(desc))).getroot()
    return {j.get("name"): j for j in root.findall("joint")}


def _conversion(desc):
    from vhip_wbc.robot.urdf_import import UrdfConversion

    return UrdfConversion(
        name=desc.name, yaml_path=desc.yaml_path, source=desc.urdf,
        foot_bodies=(desc.left_foot.body, desc.right_foot.body),
        sole_sites=(desc.left_foot.sole_site, desc.right_foot.sole_site),
        contact_points_in_foot_m=tuple(
            tuple(map(tuple, f.contact_points_in_foot_m.tolist())) for f in desc.feet),
        push_body=desc.push_body, push_site=desc.push_site,
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_converted_model_follows_the_conventions(name):
    robot = load_robot(name)
    desc, m = robot.description, robot.mj_model
    assert m.opt.timestep == 0.001
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert np.allclose(m.opt.gravity, (0, 0, -9.81))
    # motors: the URDF effort limits of the joints that are not locked
    joints = urdf_joints(name)
    movable = {n for n, j in joints.items() if j.get("type") in ("revolute", "continuous")}
    assert set(robot.joint_names) == movable - set(desc.urdf.locked_joints)
    for k, joint in enumerate(robot.joint_names):
        effort = float(joints[joint].find("limit").get("effort"))
        assert robot.torque_limit_nm[k] == pytest.approx(effort)
        lower = float(joints[joint].find("limit").get("lower"))
        assert m.joint(joint).range[0] == pytest.approx(lower, abs=1e-5)  # 6 digits written
    # the inertials are the URDF's: total mass
    urdf_mass = sum(float(link.find("inertial/mass").get("value"))
                    for link in ET.parse(urdf_path(_conversion(desc))).getroot().findall("link")
                    if link.find("inertial") is not None)
    assert robot.total_mass_kg == pytest.approx(urdf_mass, rel=URDF_TOL)
    # every mesh is an installed file of example-robot-data (nothing fetched)
    share = share_dir("example-robot-data", "example-robot-data")
    root = ET.parse(desc.mjcf_path).getroot()
    files = [Path(mesh.get("file")) for mesh in root.iter("mesh")]
    assert files and all(f.is_file() and share in f.parents for f in files)
    assert desc.mjcf_path.parent == cache_dir()


@pytest.mark.parametrize("name", ROBOTS)
def test_standing_state(name):
    """As test_robot_model.test_standing_state, without Valkyrie's stance width."""
    robot = load_robot(name)
    desc, m = robot.description, robot.mj_model
    qpos, _ = robot.standing_state()
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    com = d.subtree_com[1]
    soles = np.array([d.site(f.sole_site).xpos for f in (desc.left_foot, desc.right_foot)])
    assert abs(com[2] - desc.z0_m) < 1e-3
    assert np.all(np.abs(com[:2] - soles.mean(axis=0)[:2]) < 2e-3)
    assert np.allclose(soles[:, 2], 0.0, atol=1e-4)
    for body, geoms in zip(robot.mj_foot_body_ids, robot.mj_foot_geom_ids, strict=True):
        assert np.allclose(d.xmat[body].reshape(3, 3), np.eye(3), atol=1e-9)
        bottoms = d.geom_xpos[geoms, 2] - m.geom_size[geoms, 0]
        assert np.all(np.abs(bottoms) <= 1e-4)
    assert d.ncon == 8  # the 8 spheres, nothing else touches the floor
    assert set(d.contact.geom[:, 1]) | set(d.contact.geom[:, 0]) >= set(
        np.concatenate(robot.mj_foot_geom_ids).tolist())


def posture_at(robot, legs: dict, height_m: float) -> np.ndarray:
    """Pinocchio q with the CoM ``height_m`` above the soles and over their midpoint
    (Newton on hip pitch and knee, ankle pitch = −(hip + knee): feet and pelvis level)."""
    q = robot.q_pin(robot.standing_state()[0])
    index = {n: 7 + k for k, n in enumerate(robot.joint_names)}

    def with_legs(x):
        qx = q.copy()
        for hip, knee, ankle in legs.values():
            qx[index[hip]], qx[index[knee]], qx[index[ankle]] = x[0], x[1], -(x[0] + x[1])
        return qx

    def residual(x):
        r = base.com_above_soles(robot, with_legs(x))
        return np.array([r[0], r[2] - height_m])

    hip, knee, _ = legs["left"]
    x = np.array([q[index[hip]], q[index[knee]]])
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
    robot = load_robot(name)
    desc = robot.description
    knee = 7 + robot.joint_names.index(LEGS[name]["left"][1])
    q0 = robot.q_pin(robot.standing_state()[0])
    assert base.com_above_soles(robot, q0)[2] == pytest.approx(desc.z0_m, abs=1e-6)
    q_max = posture_at(robot, LEGS[name], desc.z_max_m)
    assert np.radians(15.0) <= q_max[knee] < q0[knee]
    for q in (q_max, posture_at(robot, LEGS[name], desc.z_min_m)):
        assert np.all(q[7:] >= robot.pin_model.lowerPositionLimit[7:])
        assert np.all(q[7:] <= robot.pin_model.upperPositionLimit[7:])


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("height", ["z_min_m", "z0_m", "z_max_m"])
def test_standing_torques_within_limits(name, height):
    """Static stance on the 8 contact points: joint torques below 80 % of the URDF limits."""
    robot = load_robot(name)
    pm = robot.pin_model
    q = posture_at(robot, LEGS[name], getattr(robot.description, height))
    pd = pm.createData()
    g = pin.computeGeneralizedGravity(pm, pd, q)
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    rows = []
    for frame, foot in zip((robot.left_foot_frame, robot.right_foot_frame),
                           robot.description.feet, strict=True):
        j6 = pin.getFrameJacobian(pm, pd, frame, pin.LOCAL_WORLD_ALIGNED)
        for p in foot.contact_points_in_foot_m:
            r = pd.oMf[frame].rotation @ p
            rows.append(j6[:3] - np.cross(r, j6[3:].T).T)
    jc = np.vstack(rows)
    forces = np.linalg.lstsq(jc[:, :6].T, g[:6], rcond=None)[0]
    assert np.allclose(jc[:, :6].T @ forces, g[:6], atol=1e-8)
    assert np.all(forces.reshape(-1, 3)[:, 2] > 0)
    tau = g[6:] - jc[:, 6:].T @ forces
    assert np.all(np.abs(tau) < 0.8 * robot.torque_limit_nm)


# ---------------------------------------------------------------- cache


def test_conversion_is_cached_and_keyed_by_its_inputs(tmp_path, monkeypatch):
    monkeypatch.setenv("VHIP_WBC_CACHE_DIR", str(tmp_path / "cache"))
    first = load_description("g1").mjcf_path
    assert first.parent == tmp_path / "cache" and first.name.startswith("g1-")
    stamp = first.stat().st_mtime_ns
    assert load_description("g1").mjcf_path == first  # reused, not converted again
    assert first.stat().st_mtime_ns == stamp
    folder = copy_robot(tmp_path, "g1")
    edit_yaml(folder, lambda d: d["urdf"].update(push_site_in_body_m=[-0.08, 0.0, 0.2]))
    changed = load_description(folder).mjcf_path
    assert changed != first and changed.is_file()
    assert len(list((tmp_path / "cache").glob("*.xml"))) == 2
    assert not list((tmp_path / "cache").glob(".*"))  # no temporary files left


# ---------------------------------------------------------------- bad input


def copy_robot(tmp_path: Path, name: str) -> Path:
    folder = tmp_path / name
    shutil.copytree(Path(paths.ROBOTS_DIR) / name, folder)
    return folder


def edit_yaml(folder: Path, edit) -> Path:
    path = folder / f"{folder.name}.yaml"
    data = yaml.safe_load(path.read_text())
    edit(data)
    path.write_text(yaml.safe_dump(data))
    return path


def cli_error(folder: Path, capsys) -> str:
    """Run a trial on the robot at ``folder``: exit 2 and one line on stderr."""
    scenario = folder.parent / "stand.yaml"
    scenario.write_text(yaml.safe_dump(
        {"robot": str(folder), "motion": "standing", "duration_s": 0.1}))
    assert main(["trial", str(scenario), "--no-log"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("VHIP_WBC_CACHE_DIR", str(tmp_path / "cache"))


def test_folder_without_description(tmp_path, capsys, private_cache):
    folder = copy_robot(tmp_path, "g1")
    (folder / "g1.yaml").unlink()
    assert "robot folder has no g1.yaml" in cli_error(folder, capsys)


BROKEN_URDF = """<robot name="broken">
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="nosuch"/>
    <axis xyz="0 1 0"/><limit effort="1" lower="-1" upper="1" velocity="1"/></joint>
</robot>
"""


@pytest.mark.parametrize(
    ("urdf", "message"),
    [
        (BROKEN_URDF, "MuJoCo cannot compile the URDF"),
        ("<robot name='x'><link name='a'>", "not a readable URDF"),
        ("<mujoco/>", "not a URDF"),
    ],
)
def test_urdf_that_does_not_compile(tmp_path, capsys, private_cache, urdf, message):
    folder = copy_robot(tmp_path, "g1")
    (folder / "broken.urdf").write_text(urdf)
    edit_yaml(folder, lambda d: d["urdf"].update(file="broken.urdf", locked_joints=[]))
    err = cli_error(folder, capsys)
    assert message in err and "broken.urdf" in err


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["feet"]["left"].update(body="left_hoof"), "feet.left.body"),
        (lambda d: d["push"].update(body="backpack"), "push.body"),
        (lambda d: d.update(pelvis_body="hips"), "pelvis_body"),
        (lambda d: d["urdf"].update(locked_joints=["left_tail_joint"]), "urdf.locked_joints"),
        (lambda d: d["urdf"].update(file="package://nosuch/robot.urdf"), "urdf.distribution"),
        (lambda d: d["urdf"].update(distribution="nosuch-robot-data"), "urdf.distribution"),
        (lambda d: d["urdf"].update(file="missing.urdf"), "urdf.file"),
        (lambda d: d["urdf"].update(push_site_in_body_m=[0, 0]), "urdf.push_site_in_body_m"),
        (lambda d: d.update(mjcf="g1.xml"), "mjcf"),
    ],
)
def test_description_naming_what_does_not_exist(tmp_path, capsys, private_cache, edit, field):
    folder = copy_robot(tmp_path, "g1")
    edit_yaml(folder, edit)
    err = cli_error(folder, capsys)
    assert f"g1.yaml: {field}: " in err


def test_missing_body_lists_the_bodies(tmp_path, private_cache):
    folder = copy_robot(tmp_path, "talos")
    edit_yaml(folder, lambda d: d["feet"]["right"].update(body="leg_right_7_link"))
    with pytest.raises(RobotError, match=r"feet\.right\.body: the converted URDF has no body "
                                         r"'leg_right_7_link'; bodies: \[.*'leg_right_6_link'"):
        load_description(folder)


def test_per_foot_contact_points_of_any_count(tmp_path, private_cache):
    """A URDF robot whose feet list their own points (5 left, 3 right): the converter
    puts one sphere per point and the sole site at each foot's mean; the QP holds the
    robot on the 8 points with the floating-base rows closed."""
    from vhip_wbc.control.wbc import WbcParams, WholeBodyController

    left = [[0.12, 0.03, -0.035], [0.12, 0.0, -0.035], [0.12, -0.03, -0.035],
            [-0.05, -0.025, -0.035], [-0.05, 0.025, -0.035]]
    right = [[0.12, 0.03, -0.035], [0.12, -0.03, -0.035], [-0.05, 0.0, -0.035]]

    def edit(d):
        del d["contact_points_in_foot_m"]
        d["feet"]["left"]["contact_points_in_foot_m"] = left
        d["feet"]["right"]["contact_points_in_foot_m"] = right

    folder = copy_robot(tmp_path, "g1")
    robot = load_robot(edit_yaml(folder, edit))
    assert robot.contact_points_per_foot == (5, 3) and robot.n_contact_points == 8
    m, desc = robot.mj_model, robot.description
    for geoms, foot, points in zip(robot.mj_foot_geom_ids, desc.feet, (left, right), strict=True):
        bottoms = m.geom_pos[geoms] - np.array([0.0, 0.0, 0.005])
        np.testing.assert_allclose(bottoms, points, atol=URDF_TOL)
        sole = m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, foot.sole_site)]
        np.testing.assert_allclose(sole, np.mean(points, axis=0), atol=URDF_TOL)  # 6 digits
    wbc = WholeBodyController(robot, WbcParams(friction_mu=desc.friction_mu), 0.002)
    qpos, qvel = robot.standing_state()
    q, v = robot.q_pin(qpos), robot.v_pin(qpos, qvel)
    wbc.set_references_from_state(q)
    for _ in range(20):
        wbc.update_kinematics(q, v)
        sol = wbc.solve(np.zeros(3))
    assert sol.status == 0 and sol.base_residual < 1e-4
    assert sol.contact_forces_n.shape == (8, 3)
    weight = robot.total_mass_kg * 9.81
    total = sol.contact_forces_n.sum(axis=0)
    np.testing.assert_allclose(total, [0.0, 0.0, weight], atol=1e-3 * weight)
