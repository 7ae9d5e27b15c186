"""Kinematic models: the unicycle, the dynamically extended unicycle, the differential drive."""

from nonholo._core import DiffDrive, extended_step, unicycle_step, wrap_angle

__all__ = ["DiffDrive", "extended_step", "unicycle_step", "wrap_angle"]
