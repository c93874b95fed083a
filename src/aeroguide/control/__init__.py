"""Guidance laws of sections PROBLEM FORMULATION and CONTROL, and goal sequencing."""

from aeroguide.control.guidance import (
    LAW_GAMMA,
    LAW_GAMMA_H,
    guidance,
    pack_controllers,
    robot_reference,
)
from aeroguide.control.waypoints import advance_goal

__all__ = [
    "LAW_GAMMA",
    "LAW_GAMMA_H",
    "advance_goal",
    "guidance",
    "pack_controllers",
    "robot_reference",
]
