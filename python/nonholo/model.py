"""Kinematic models: the unicycle, the dynamically extended unicycle, the differential drive,
and the robot (its bounds, drive and radius) that every planner, tracker and plant shares."""

from nonholo._core import AT_REST, DiffDrive, Robot, extended_step, unicycle_step, wrap_angle

__all__ = ["AT_REST", "DiffDrive", "Robot", "extended_step", "unicycle_step", "wrap_angle"]
