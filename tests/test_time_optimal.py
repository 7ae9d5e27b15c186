"""Time-optimal scaling from Python: the result object, a closed form, the errors."""

import math

import nonholo as nh
import numpy as np
import pytest

ROBOT = nh.Robot(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0)


def lecture_plan():
    return nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)


def test_result_describes_the_profile():
    plan = lecture_plan()
    result = plan.time_optimal(ROBOT)
    assert result.duration == result.trajectory.duration
    assert result.duration < plan.rescaled(v_max=0.5, omega_max=1.0).duration
    assert len(result.knot_times) == len(result.arc_length) == len(result.speed) == len(result.active)
    assert result.arc_length[0] == 0.0 and result.arc_length[-1] == pytest.approx(plan.length, rel=1e-12)
    assert np.all(np.diff(result.arc_length) > 0) and np.all(np.diff(result.knot_times) > 0)
    assert np.all(result.speed <= 0.5 * (1 + 1e-9))
    assert result.speed[0] == pytest.approx(0.5) and result.speed[-1] == pytest.approx(0.5)
    assert set(result.active) <= {"none", "v_max", "omega_max", "a_max", "omega_dot_max", "wheel_speed_max"}
    assert {"v_max", "omega_max", "a_max"} <= set(result.active)
    assert result.certified and result.caveat is None and result.compute_time > 0
    s = result.trajectory.sample(np.linspace(0, result.duration, 30001))
    assert np.abs(s.v).max() <= 0.5 * (1 + 1e-6) and np.abs(s.omega).max() <= 1 + 1e-6
    assert np.abs(s.a).max() <= 0.5 * (1 + 1e-6) and np.abs(s.omega_dot).max() <= 2 * (1 + 1e-6)


def test_knots_only_is_faster_and_says_so():
    plan = lecture_plan()
    everywhere, knots = plan.time_optimal(ROBOT), plan.time_optimal(ROBOT, hold="knots")
    assert knots.caveat == "the bounds were imposed at the knots only (Hold::AtKnots)" and not knots.certified
    # Holding the bounds between knots costs at most 0.1 % of the duration.
    assert knots.duration <= everywhere.duration <= knots.duration * 1.001


def test_rest_to_rest_on_a_straight_line_is_the_trapezoid():
    plan = nh.plan_flat((0, 0, 0.3, 0), (4 * math.cos(0.3), 4 * math.sin(0.3), 0.3, 0), 10.0)
    robot = nh.Robot(v_max=1.0, a_max=0.5, omega_max=math.inf, omega_dot_max=math.inf)
    # The flat plan's parameter is its time, so its speed varies along u and the enclosures
    # cost a little (within the 0.1 % promised); at the knots alone the law is the trapezoid.
    assert plan.time_optimal(robot).duration == pytest.approx(4.0 / 1.0 + 1.0 / 0.5, rel=1e-3)
    assert plan.time_optimal(robot, hold="knots").duration == pytest.approx(4.0 / 1.0 + 1.0 / 0.5, rel=1e-4)


def test_wheel_speed_limit_of_a_drive():
    drive = nh.DiffDrive(wheel_radius=0.05, track_width=0.3, wheel_speed_max=11.0)
    result = lecture_plan().time_optimal(nh.Robot(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0, drive=drive))
    s = result.trajectory.sample(result.knot_times)
    wheels = np.array([drive.wheel_speeds(v, w) for v, w in zip(s.v, s.omega, strict=True)])
    assert np.abs(wheels).max() <= 11.0 * (1 + 1e-9)
    assert "wheel_speed_max" in result.active


def test_a_slow_start_begins_at_the_fastest_speed_the_bounds_allow():
    # Replanning in motion at 0.8 m/s onto a path bounded by v_max = 0.5 m/s: start at 0.5.
    result = lecture_plan().time_optimal(ROBOT, v_start=0.8, slow_start=True)
    assert result.speed[0] == pytest.approx(0.5, abs=1e-9)
    assert result.duration == pytest.approx(lecture_plan().time_optimal(ROBOT, v_start=0.5).duration, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(v_start=0.8), nh.InfeasibleError, "v_start=0.8 m/s exceeds the bound v_max at the start of the path"),
        (dict(robot=ROBOT.replace(v_max=float("inf"))), nh.InvalidInputError, "v_max=inf must be finite [m/s]"),
        (dict(v_end=-1.0), nh.InvalidInputError, "v_end=-1.0 must be >= 0 [m/s]"),
        (dict(grid=1), nh.InvalidInputError, "grid=1 must be >= 2 (intervals)"),
        (dict(hold="between"), nh.InvalidInputError, "hold='between' must be one of 'everywhere', 'knots'"),
        (dict(tolerance=0.0), nh.InvalidInputError, "tolerance=0.0 must be > 0 [fraction of a bound] (inf for no bound)"),
        (dict(a_lat_max=-1.0), nh.InvalidInputError, "a_lat_max=-1.0 must be > 0 [m/s^2] (inf for no bound)"),
        (dict(robot=dict(v_max=0.5)), nh.InvalidInputError, "robot must be a nonholo.Robot, got dict"),
    ],
)
def test_bad_bounds_say_which(kwargs, error, message):
    with pytest.raises(error) as info:
        lecture_plan().time_optimal(**{"robot": ROBOT, **kwargs})
    assert str(info.value) == message
