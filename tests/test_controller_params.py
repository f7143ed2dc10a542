"""Parameter precedence of the thesis controllers: scenario > robot description > thesis."""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import pytest

from vhip_wbc.controllers.params import ThesisParams, vertical_motion_params, walking_height_params
from vhip_wbc.exceptions import ParameterError
from vhip_wbc.robot.model import load_robot
from vhip_wbc.spec import WalkingSpec


def _robot_with(**vertical_motion):
    """valkyrie_scale with its description's vertical_motion table replaced."""
    robot = load_robot("valkyrie_scale")
    desc = dataclasses.replace(robot.description, vertical_motion=MappingProxyType(vertical_motion),
                               z_max_m=1.08)

    class Robot:  # the real robot with another description
        description = desc

        def __getattr__(self, name):
            return getattr(robot, name)

    return Robot()


def test_standing_precedence_scenario_over_robot_over_thesis():
    robot = _robot_with(zdd_c=3.0, jerk_max=120.0)
    p = vertical_motion_params(robot, ThesisParams(jerk_max=50.0, height_kp=40.0), "s.yaml", z0_m=1.0)
    assert p.jerk_max == 50.0  # scenario
    assert p.zdd_c == 3.0  # robot description
    assert p.alpha == 0.4 and p.icp_error_min_m == 0.03  # thesis (5-2-1)
    assert p.z_max_m == 1.08  # robot description's height_m.z_max
    assert p.z_min_m == robot.description.z_min_m  # lowering first by default
    assert p.gains.kp == 40.0 and p.gains.kd == 14.0
    assert vertical_motion_params(robot, ThesisParams(lower_first=False), "s", 1.0).z_min_m is None
    assert vertical_motion_params(robot, ThesisParams(z_max_m=1.2), "s", 1.0).z_max_m == 1.2


def test_standing_params_errors_name_the_scenario_field():
    with pytest.raises(ParameterError) as e:
        vertical_motion_params(_robot_with(), ThesisParams(z_max_m=0.9), "s.yaml", z0_m=1.0)
    assert str(e.value).startswith("s.yaml: controller.z_max_m:")


def test_walking_precedence_uses_the_walking_defaults_not_the_standing_table():
    robot = _robot_with(zdd_c=3.0, jerk_max=120.0, alpha=0.7)
    p = walking_height_params(robot, ThesisParams(), WalkingSpec(), 0.955, "w.yaml")
    assert (p.zdd_c, p.jerk_max) == (5.0, 200.0)  # section 6-3-1, not the robot's standing values
    assert p.alpha == 0.7 and p.z_max_m == 1.08  # the robot's alpha and z_max
    q = walking_height_params(robot, ThesisParams(zdd_c=4.0, alpha=0.5), WalkingSpec(), 0.955, "w")
    assert (q.zdd_c, q.alpha) == (4.0, 0.5)
