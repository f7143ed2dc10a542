"""Robots: YAML descriptions and the MuJoCo + Pinocchio models built from one MJCF."""

from vhip_wbc.robot.description import (
    FootDescription,
    RobotDescription,
    available_robots,
    load_description,
)
from vhip_wbc.robot.model import RobotModel, load_robot

__all__ = [
    "FootDescription",
    "RobotDescription",
    "RobotModel",
    "available_robots",
    "load_description",
    "load_robot",
]
