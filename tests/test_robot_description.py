"""Robot descriptions: the shipped robots load; bad ones raise RobotError naming file and field."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from vhip_wbc import paths
from vhip_wbc.exceptions import InputError, RobotError
from vhip_wbc.robot import load_description, load_robot

ROBOTS = ["valkyrie_scale", "atlas_scale"]


def copy_robot(tmp_path: Path, name: str = "valkyrie_scale") -> Path:
    folder = tmp_path / name
    shutil.copytree(Path(paths.ROBOTS_DIR) / name, folder)
    return folder


def edit_yaml(folder: Path, edit) -> Path:
    path = folder / f"{folder.name}.yaml"
    data = yaml.safe_load(path.read_text())
    edit(data)
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("name", ROBOTS)
def test_shipped_robots_load(name):
    desc = load_description(name)
    assert desc.name == name
    assert desc.mjcf_path.is_file() and desc.yaml_path.is_file()
    for foot in desc.feet:
        assert foot.contact_points_in_foot_m.shape == (4, 3)
    assert desc.floor_geoms is None  # the ground: every geom of the world body
    assert desc.z_min_m < desc.z0_m < desc.z_max_m
    assert 0 < desc.friction_mu < 1.0  # margin below MuJoCo's 1.0
    with pytest.raises(TypeError):
        desc.nominal_posture_rad["left_knee_pitch"] = 0.0  # read-only
    with pytest.raises(ValueError):
        desc.left_foot.contact_points_in_foot_m[0, 0] = 0.0


def test_thesis_numbers():
    val = load_description("valkyrie_scale")
    assert (val.mass_kg, val.z0_m, val.z_max_m, val.z_min_m) == (127.3, 1.0, 1.065, 0.87)
    assert dict(val.vertical_motion) == {
        "zdd_c": 2.4, "jerk_max": 80.0, "alpha": 0.4, "icp_error_min_m": 0.03
    }
    pts = val.right_foot.contact_points_in_foot_m
    assert np.ptp(pts[:, 0]) == pytest.approx(0.24) and np.ptp(pts[:, 1]) == pytest.approx(0.14)
    atlas = load_description("atlas_scale")
    assert (atlas.mass_kg, atlas.z0_m, atlas.z_max_m) == (155.9, 1.10, 1.17)


def test_load_by_folder_and_yaml_path():
    folder = Path(paths.ROBOTS_DIR) / "valkyrie_scale"
    assert load_description(folder).yaml_path == folder.resolve() / "valkyrie_scale.yaml"
    assert load_description(folder / "valkyrie_scale.yaml").yaml_path == (
        load_description("valkyrie_scale").yaml_path
    )
    assert load_robot(folder) is load_robot("valkyrie_scale")


def test_unknown_robot_lists_the_available_ones():
    with pytest.raises(RobotError, match="unknown robot 'nao'.*valkyrie_scale") as info:
        load_description("nao")
    assert isinstance(info.value, InputError)


def test_missing_yaml_in_folder(tmp_path):
    folder = copy_robot(tmp_path)
    (folder / "valkyrie_scale.yaml").unlink()
    with pytest.raises(RobotError, match="valkyrie_scale.yaml"):
        load_description(folder)


def test_missing_mjcf(tmp_path):
    folder = copy_robot(tmp_path)
    (folder / "valkyrie_scale.xml").unlink()
    with pytest.raises(RobotError, match=r"valkyrie_scale\.yaml: mjcf: MJCF file not found"):
        load_description(folder)


@pytest.mark.parametrize(
    "drop, field",
    [
        (("friction_mu",), "friction_mu"),
        (("height_m", "z_max"), "height_m.z_max"),
        (("feet", "left", "sole_site"), "feet.left.sole_site"),
        (("vertical_motion", "alpha"), "vertical_motion.alpha"),
        (("fall",), "fall"),
    ],
)
def test_missing_field(tmp_path, drop, field):
    folder = copy_robot(tmp_path)

    def edit(data):
        table = data
        for key in drop[:-1]:
            table = table[key]
        del table[drop[-1]]

    path = edit_yaml(folder, edit)
    with pytest.raises(RobotError) as info:
        load_description(path)
    assert str(info.value).startswith(f"{path.resolve()}: {field}: missing required field")
    assert info.value.field == field


@pytest.mark.parametrize(
    "key, value, field, allowed",
    [
        ("mass_kg", "heavy", "mass_kg", "expected a number"),
        ("friction_mu", -0.3, "friction_mu", "positive"),
        ("contact_points_in_foot_m", [[0, 0, 0]], "contact_points_in_foot_m", "at least 3"),
        ("contact_points_in_foot_m", [[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]],
         "contact_points_in_foot_m", "not all on one line"),
        ("contact_points_in_foot_m", [[0, 0, 0], [0.1, 0, 0], [0, 0, 0], [0, 0.1, 0]],
         "contact_points_in_foot_m", "distinct"),
        ("contact_points_in_foot_m", [[0, 0], [0.1, 0], [0, 0.1]], "contact_points_in_foot_m",
         r"\[x, y, z\]"),
        ("floor_geoms", "floor", "floor_geoms", "non-empty list of MJCF geom names"),
        ("floor_geoms", [], "floor_geoms", "non-empty list of MJCF geom names"),
        ("spine_joints", "spine_yaw", "spine_joints", "list of joint names"),
    ],
)
def test_mistyped_field(tmp_path, key, value, field, allowed):
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda data: data.__setitem__(key, value))
    with pytest.raises(RobotError, match=allowed) as info:
        load_description(path)
    assert str(info.value).startswith(f"{path.resolve()}: {field}: ")


@pytest.mark.parametrize("heights", [(1.0, 1.1, 1.065), (0.87, 1.0, 0.95), (1.0, 1.0, 1.065)])
def test_inconsistent_heights(tmp_path, heights):
    folder = copy_robot(tmp_path)
    z_min, z0, z_max = heights
    path = edit_yaml(
        folder, lambda d: d.__setitem__("height_m", {"z0": z0, "z_min": z_min, "z_max": z_max})
    )
    with pytest.raises(RobotError, match="z_min < z0 < z_max") as info:
        load_description(path)
    assert str(info.value).startswith(f"{path.resolve()}: height_m: ")


def test_mass_mismatch_with_mjcf(tmp_path):
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda d: d.__setitem__("mass_kg", 120.0))
    with pytest.raises(RobotError, match=r"mass_kg: the MJCF's total mass is 127\.3000 kg"):
        load_robot(path)


def test_unknown_posture_joint(tmp_path):
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda d: d["nominal_posture_rad"].__setitem__("left_toe", 0.1))
    with pytest.raises(RobotError, match="nominal_posture_rad.left_toe: unknown joint"):
        load_robot(path)


def test_posture_outside_joint_range(tmp_path):
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda d: d["nominal_posture_rad"].__setitem__("left_knee_pitch", 3))
    with pytest.raises(RobotError, match="nominal_posture_rad.left_knee_pitch: 3.0 rad is outside"):
        load_robot(path)


def test_contact_points_must_match_the_spheres(tmp_path):
    folder = copy_robot(tmp_path)
    path = edit_yaml(
        folder, lambda d: d["contact_points_in_foot_m"][0].__setitem__(0, 0.2)
    )
    with pytest.raises(RobotError, match="contact_points_in_foot_m: no colliding sphere"):
        load_robot(path)


def _per_foot(data: dict, left: list, right: list) -> None:
    """Move the points from the shared top-level list into each foot's own list."""
    del data["contact_points_in_foot_m"]
    data["feet"]["left"]["contact_points_in_foot_m"] = left
    data["feet"]["right"]["contact_points_in_foot_m"] = right


def test_per_foot_contact_points_equal_the_shared_form(tmp_path):
    """The points listed per foot load like the top-level shorthand (same robot)."""
    shared = load_robot("valkyrie_scale")
    pts = shared.description.left_foot.contact_points_in_foot_m.tolist()
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda d: _per_foot(d, pts, pts))
    robot = load_robot(path)
    assert robot.description.left_foot.contact_points_field == "feet.left.contact_points_in_foot_m"
    for a, b in zip(robot.mj_foot_geom_ids, shared.mj_foot_geom_ids, strict=True):
        assert a.tolist() == b.tolist()
    assert robot.contact_points_per_foot == (4, 4) and robot.n_contact_points == 8


@pytest.mark.parametrize("where", ["left", "both"])
def test_contact_points_in_one_form_only(tmp_path, where):
    folder = copy_robot(tmp_path)

    def edit(d):
        pts = d["contact_points_in_foot_m"]
        if where == "both":
            d["feet"]["left"]["contact_points_in_foot_m"] = pts
        else:
            _per_foot(d, pts, pts)
            del d["feet"]["right"]["contact_points_in_foot_m"]

    path = edit_yaml(folder, edit)
    field = "feet.left" if where == "both" else "feet.right"
    allowed = "not both" if where == "both" else "missing required field"
    with pytest.raises(RobotError, match=allowed) as info:
        load_description(path)
    assert str(info.value).startswith(f"{path.resolve()}: {field}.contact_points_in_foot_m: ")


def test_per_foot_points_must_match_that_foots_spheres(tmp_path):
    folder = copy_robot(tmp_path)

    def edit(d):
        pts = d["contact_points_in_foot_m"]
        _per_foot(d, pts, pts[:3])  # the right foot has a fourth sphere no point names

    path = edit_yaml(folder, edit)
    with pytest.raises(RobotError, match="feet.right.contact_points_in_foot_m: the right foot must "
                                         "have exactly 3 colliding spheres"):
        load_robot(path)


def test_floor_geoms_must_exist_and_not_be_feet(tmp_path):
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda d: d.__setitem__("floor_geoms", ["ground"]))
    with pytest.raises(RobotError, match="floor_geoms: the MJCF has no geom named 'ground'"):
        load_robot(path)
    path = edit_yaml(folder, lambda d: d.__setitem__("floor_geoms", ["left_foot_contact_0"]))
    with pytest.raises(RobotError, match="floor_geoms: geom 'left_foot_contact_0' is a foot"):
        load_robot(path)


def test_no_world_geom_needs_floor_geoms(tmp_path):
    """Without floor_geoms the ground is the world body's geoms: there must be one."""
    folder = copy_robot(tmp_path)
    xml = folder / "valkyrie_scale.xml"
    text = xml.read_text()
    start = text.index('<geom name="floor"')
    xml.write_text(text[:start] + text[text.index("/>", start) + 2:])
    with pytest.raises(RobotError, match="floor_geoms: the MJCF's world body has no geom"):
        load_robot(folder / "valkyrie_scale.yaml")


def test_unknown_push_site(tmp_path):
    folder = copy_robot(tmp_path)
    path = edit_yaml(folder, lambda d: d["push"].__setitem__("site", "nowhere"))
    with pytest.raises(RobotError, match="push.site: the MJCF has no site named 'nowhere'"):
        load_robot(path)
