"""Robots with any number of contact points per foot and any ground geom name.

The robots here are built in a temporary folder from valkyrie_scale's files: two more
5 mm spheres per foot at the middle of the sole's long edges (6 points per foot: the
corners and the mid-edge points), listed per foot in the description in an order that
differs from the MJCF's and between the feet, and the floor plane renamed ``ground``.
The oracles are MuJoCo's own contact forces and kinematics (independent of the QP),
the sphere names the fixture placed at each point, and m g.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from vhip_wbc import paths
from vhip_wbc.recording.trial_log import polygon_columns, read_trial_recording
from vhip_wbc.robot.model import load_robot
from vhip_wbc.scenario import parse_scenario
from vhip_wbc.sim.simulator import Simulator
from vhip_wbc.trial import assemble, run_trial

SPHERE_R_M = 0.005
SOLE_Z_M = -0.09  # valkyrie_scale: sole plane in the foot frame
#: valkyrie_scale's sole: the 4 corner spheres (MJCF order 0-3) and the two mid-edge
#: spheres this fixture adds (4: left edge, 5: right edge), (x, y) in the foot frame, m
SOLE_XY_M = {0: (0.15, 0.07), 1: (0.15, -0.07), 2: (-0.09, -0.07), 3: (-0.09, 0.07),
             4: (0.03, 0.07), 5: (0.03, -0.07)}
#: description order of each foot's points, as MJCF sphere indices (around the sole,
#: starting at different corners; a 4-point right foot omits the mid-edge spheres)
ORDER = {"left": (0, 1, 5, 2, 3, 4), "right": (3, 4, 0, 1, 5, 2)}
ORDER_4 = (2, 3, 0, 1)


def build_robot(folder: Path, name: str, *, right_order: tuple[int, ...] = ORDER["right"],
                named_ground: bool = False) -> Path:
    """A copy of valkyrie_scale with the given contact spheres per foot; returns its yaml.

    ``named_ground``: the world body also holds a box ``marker`` 3 m ahead and the
    description names the ground in ``floor_geoms: [ground]``.
    """
    folder.mkdir(parents=True)
    src = Path(paths.ROBOTS_DIR) / "valkyrie_scale"
    for f in src.iterdir():
        if f.suffix != ".yaml":
            shutil.copy(f, folder / f.name)
    xml_path = folder / "valkyrie_scale.xml"
    xml = xml_path.read_text()
    floor = re.search(r'<geom name="floor".*?/>', xml, flags=re.S)
    assert floor is not None
    ground = floor.group(0).replace('name="floor"', 'name="ground"')
    if named_ground:
        ground += ('<geom name="marker" type="box" size="0.05 0.05 0.05" pos="3 0 0.05" '
                   'contype="0" conaffinity="0"/>')
    xml = xml.replace(floor.group(0), ground)
    orders = {"left": ORDER["left"], "right": right_order}
    for side, order in orders.items():
        last = f'<geom name="{side}_foot_contact_3" class="foot_contact" pos="-0.09 0.07 -0.085"/>'
        assert last in xml
        extra = "".join(
            f'<geom name="{side}_foot_contact_{k}" class="foot_contact" '
            f'pos="{SOLE_XY_M[k][0]} {SOLE_XY_M[k][1]} {SOLE_Z_M + SPHERE_R_M}"/>'
            for k in (4, 5) if k in order)
        xml = xml.replace(last, last + extra)
    xml_path.write_text(xml)

    desc = yaml.safe_load((src / "valkyrie_scale.yaml").read_text())
    desc["name"] = name
    del desc["contact_points_in_foot_m"]
    for side, order in orders.items():
        desc["feet"][side]["contact_points_in_foot_m"] = [
            [SOLE_XY_M[k][0], SOLE_XY_M[k][1], SOLE_Z_M] for k in order]
    if named_ground:
        desc["floor_geoms"] = ["ground"]
    yaml_path = folder / f"{name}.yaml"
    yaml_path.write_text(yaml.safe_dump(desc))
    return yaml_path


@pytest.fixture(scope="module")
def six_point_yaml(tmp_path_factory) -> Path:
    return build_robot(tmp_path_factory.mktemp("robots") / "valkyrie_6pt", "valkyrie_6pt")


@pytest.fixture(scope="module")
def uneven_yaml(tmp_path_factory) -> Path:
    """6 points on the left foot, 4 on the right; the ground named in floor_geoms."""
    return build_robot(tmp_path_factory.mktemp("robots") / "valkyrie_6_4", "valkyrie_6_4",
                       right_order=ORDER_4, named_ground=True)


def _expected_geom_names(order_by_side: dict[str, tuple[int, ...]]) -> list[list[str]]:
    return [[f"{side}_foot_contact_{k}" for k in order_by_side[side]] for side in ("left", "right")]


def test_model_reads_the_points_per_foot(six_point_yaml, uneven_yaml):
    for path, orders, counts in ((six_point_yaml, ORDER, (6, 6)),
                                 (uneven_yaml, {"left": ORDER["left"], "right": ORDER_4}, (6, 4))):
        robot = load_robot(path)
        m = robot.mj_model
        assert robot.contact_points_per_foot == counts
        assert robot.n_contact_points == sum(counts)
        assert robot.contact_point_foot.tolist() == [0] * counts[0] + [1] * counts[1]
        names = [[m.geom(int(g)).name for g in ids] for ids in robot.mj_foot_geom_ids]
        assert names == _expected_geom_names(orders)  # spheres in the description's order
        (ground,) = robot.mj_ground_geom_ids
        assert m.geom(int(ground)).name == "ground"
    # floor_geoms leaves the world body's other geom (the marker) out of the ground
    m = load_robot(uneven_yaml).mj_model
    assert sorted(m.geom(g).name for g in np.flatnonzero(m.geom_bodyid == 0)) == ["ground", "marker"]


def test_six_point_robot_stands_two_seconds(six_point_yaml, tmp_path):
    """run_trial on the 12-point robot: still, every point loaded, MuJoCo agrees with ρ."""
    robot = load_robot(six_point_yaml)
    scenario = parse_scenario({"robot": str(six_point_yaml), "motion": "standing",
                               "duration_s": 2.0, "sim": {"early_stop": False}}, source="<test>")
    result = run_trial(scenario, out_dir=tmp_path, log=True, log_name="stand6")
    assert result.recovered and result.reason == "recovered"
    assert result.ticks == 1000
    log = read_trial_recording(tmp_path / "stand6.mcap")
    contact = log.channels["/contact"]
    qp_f, mj_f = contact["qp_forces"], contact["mj_forces"]
    assert qp_f.shape == mj_f.shape == contact["points"].shape == (1000, 12, 3)
    assert log.channels["/polygon"]["vertices"].shape == (1000, 13, 2)

    # CoM drift and foot slip, from the logged MuJoCo state (MuJoCo's kinematics)
    m = robot.mj_model
    d = mujoco.MjData(m)
    qpos = log.channels["/state"]["qpos"]
    com = np.empty((len(qpos), 3))
    feet = np.empty((len(qpos), 2, 3))
    for i, q in enumerate(qpos):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        com[i] = d.subtree_com[1]
        feet[i] = d.xpos[list(robot.mj_foot_body_ids)]
    assert np.linalg.norm(com - com[0], axis=1).max() < 1e-3
    assert np.linalg.norm(feet[:, :, :2] - feet[0, :, :2], axis=2).max() < 1e-3
    assert log.channels["/qp"]["base_residual"].max() < 1e-4

    settled = slice(50, None)  # after the first 0.1 s
    weight = robot.total_mass_kg * 9.81
    np.testing.assert_allclose(mj_f[settled, :, 2].sum(axis=1), weight, rtol=0.01)
    assert np.all(qp_f[:, :, 2] > 0.0)  # each of the 12 points carries load in the QP
    assert np.all(mj_f[settled, :, 2] > 0.0)  # and in MuJoCo
    for sl in robot.contact_point_slices:  # per foot: MuJoCo's sum of points vs the QP's
        np.testing.assert_allclose(mj_f[settled, sl].sum(axis=1), qp_f[settled, sl].sum(axis=1),
                                   rtol=0.03, atol=0.01 * weight)
        np.testing.assert_allclose(mj_f[settled, sl, 2].sum(axis=1),
                                   qp_f[settled, sl, 2].sum(axis=1), rtol=0.03)


def test_uneven_feet_and_named_ground_stand(uneven_yaml):
    """6 + 4 points, ground named in floor_geoms: the QP's wrench bookkeeping per foot
    closes the floating-base equations (RNEA), MuJoCo carries m g on the 10 spheres."""
    trial = assemble(parse_scenario({"robot": str(uneven_yaml)}, source="<test>"))
    robot, ctrl, sim, state = trial.robot, trial.controller, trial.sim, trial.state
    d = sim.data
    ctrl.reset(0.0, state)
    com0 = ctrl.wbc.update_kinematics(robot.q_pin(d.qpos), robot.v_pin(d.qpos, d.qvel)).com_m
    for _ in range(250):
        state.q[:], state.v[:] = robot.q_pin(d.qpos), robot.v_pin(d.qpos, d.qvel)
        out = ctrl.step(float(d.time), state)
        sim.step(out.tau_nm)
        assert ctrl.solution.base_residual < 1e-4
    forces, points, body_contact, _ = sim.contacts()
    assert forces.shape == points.shape == (10, 3)
    assert not body_contact
    assert forces[:, 2].sum() == pytest.approx(robot.total_mass_kg * 9.81, rel=0.01)
    assert np.all(forces[:, 2] > 0.0)
    qp = ctrl.solution.contact_forces_n
    assert qp.shape == (10, 3)
    for sl in robot.contact_point_slices:
        assert forces[sl, 2].sum() == pytest.approx(qp[sl, 2].sum(), rel=0.03)
    kin = ctrl.wbc.update_kinematics(robot.q_pin(d.qpos), robot.v_pin(d.qpos, d.qvel))
    assert np.linalg.norm(kin.com_m - com0) < 1e-3
    # MuJoCo's contact positions are the description's points (sphere bottoms), per foot
    np.testing.assert_allclose(points[:, :2], kin.contact_points_m[:, :2], atol=1e-4)


def test_uneven_feet_walk_three_steps(uneven_yaml, tmp_path):
    """Walking swaps the feet's ρ blocks (6 and 4 points): 3 steps land within 1 cm, and
    in single support the logged support polygon is the stance foot's points only."""
    robot = load_robot(uneven_yaml)
    scenario = parse_scenario({"robot": str(uneven_yaml), "motion": "walking",
                               "walking": {"steps": 3}}, source="<test>")
    result = run_trial(scenario, out_dir=tmp_path, log=True, log_name="walk")
    assert result.recovered and result.steps_completed == 3
    assert result.max_footstep_error_m < 0.01
    assert result.max_base_residual < 1e-4
    log = read_trial_recording(tmp_path / "walk.mcap")
    points = log.channels["/contact"]["points"][:, :, :2]
    verts = log.channels["/polygon"]["vertices"]
    n_verts = log.channels["/polygon"]["n_vertices"]
    assert verts.shape[1] == 11
    in_contact = log.channels["/contact"]["feet_loaded"]  # the harness's own measurement
    single = np.flatnonzero(in_contact.sum(axis=1) == 1)
    assert single.size > 100
    for i in single[::10]:
        stance = robot.contact_point_slices[int(np.argmax(in_contact[i]))]
        own = points[i, stance]
        assert n_verts[i] <= len(own)
        gaps = np.linalg.norm(verts[i, : n_verts[i], None] - own[None], axis=2).min(axis=1)
        assert gaps.max() < 1e-12  # every vertex is one of the stance foot's points


def test_body_touching_the_renamed_ground_is_a_fall(six_point_yaml):
    """The fall check uses the ground set: a shin through the ``ground`` plane counts."""
    robot = load_robot(six_point_yaml)
    sim = Simulator(robot, 0.001, 0.002)
    qpos, qvel = robot.standing_state()
    sim.reset(qpos, qvel)
    assert not sim.contacts()[2]
    low = qpos.copy()
    low[2] -= 0.4  # the legs sink into the floor
    sim.reset(low, qvel)
    assert sim.contacts()[2]


def test_polygon_columns_splits_points_per_foot():
    """Walking logs: the hull uses only the points of the feet in contact, 3 + 5 here."""
    left = [(0, 0), (1, 0), (0, 1)]
    right = [(5, 0), (6, 0), (6, 1), (5, 1), (5.5, 0.5)]
    pts = np.zeros((2, 8, 3))
    pts[:, :, :2] = left + right
    verts, counts = polygon_columns(pts, np.array([[1, 0], [0, 1]]), (3, 5))
    assert verts.shape == (2, 9, 2)
    assert counts.tolist() == [3, 4]
    assert {tuple(v) for v in verts[0, :3]} == set(left)
    assert {tuple(v) for v in verts[1, :4]} == set(right[:4])
