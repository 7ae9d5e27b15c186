"""nonholo: motion control for nonholonomic wheeled robots.

Plan by differential flatness, scale time under bounds, simulate. SI units, radians, REP 103
frames (x forward, y left, θ counter-clockwise); arrays are float64 with time on axis 0.
"""

from nonholo.control import (
    TRACKERS,
    Controller,
    FlatnessTracker,
    KanayamaTracker,
    LqrTracker,
    MpcTracker,
    PostureRegulator,
    PurePursuit,
    PurePursuitTracker,
    TrackThenPark,
)
from nonholo.errors import InfeasibleError, InvalidInputError
from nonholo.model import AT_REST, DiffDrive, Robot, extended_step, unicycle_step, wrap_angle
from nonholo.path import (
    Path,
    PathGeometry,
    arc_path,
    clothoid_path,
    compose,
    curvature_path,
    line_path,
    plan_path,
    waypoint_path,
)
from nonholo.sim import BatchMetrics, BatchRuns, Metrics, SimResult, simulate, simulate_many
from nonholo.trajectory import (
    FIELDS,
    LECTURE_GOAL,
    LECTURE_START,
    LECTURE_TF,
    State,
    TimeOptimalResult,
    Trajectory,
    TrajectorySample,
    circle,
    figure_eight,
    line,
    plan_flat,
)

__all__ = [
    "AT_REST",
    "FIELDS",
    "LECTURE_GOAL",
    "LECTURE_START",
    "LECTURE_TF",
    "TRACKERS",
    "Controller",
    "FlatnessTracker",
    "KanayamaTracker",
    "LqrTracker",
    "BatchMetrics",
    "BatchRuns",
    "Metrics",
    "Path",
    "PathGeometry",
    "arc_path",
    "clothoid_path",
    "compose",
    "curvature_path",
    "line_path",
    "plan_path",
    "waypoint_path",
    "MpcTracker",
    "PostureRegulator",
    "PurePursuit",
    "PurePursuitTracker",
    "SimResult",
    "TrackThenPark",
    "simulate",
    "simulate_many",
    "circle",
    "figure_eight",
    "line",
    "DiffDrive",
    "Robot",
    "InfeasibleError",
    "InvalidInputError",
    "State",
    "TimeOptimalResult",
    "Trajectory",
    "TrajectorySample",
    "extended_step",
    "plan_flat",
    "unicycle_step",
    "wrap_angle",
]
__version__ = "0.1.0"
