"""The fixed suite of references on which the trackers are compared (``nonholo compare``,
``benches/controllers.py``)."""

from __future__ import annotations

import math

from nonholo.model import Robot
from nonholo.trajectory import Trajectory, circle, figure_eight, line, plan_flat

ROBOT = Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
"""The robot the trackers are compared on."""
TIMING = Robot(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0)
"""The bounds of the suite's time-optimal references: half the robot's, room to correct errors."""


def references() -> dict[str, Trajectory]:
    """Straight line, circle, figure eight, the lecture case, the westward case, a start at rest."""
    lecture = plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)
    westward = plan_flat((5, 0, -math.pi, 0.5), (0, 0, -math.pi, 0.5), 15.0)
    from_rest = plan_flat((0, 0, math.pi / 2, 0.0), (3, 2, 0.0, 0.0), 12.0)
    return {
        "straight": line((0.0, 0.0, 0.3), length=6.0, speed=0.5),
        "circle": circle((0.0, 0.0), radius=1.5, speed=0.5),
        "figure eight": figure_eight((0.0, 0.0), size=2.0, period=30.0),
        "lecture": lecture.time_optimal(TIMING).trajectory,
        "westward": westward.time_optimal(TIMING).trajectory,
        "start at rest": from_rest.time_optimal(TIMING).trajectory,
    }
