"""Flatness planning from Python, against an independent numpy solve of the boundary value
problem, and the pinned errors of the API edge."""

import math
import os

import nonholo as nh
import numpy as np
import pytest

LECTURE = dict(start=(0.0, 0.0, -math.pi / 2, 0.5), goal=(5.0, 5.0, -math.pi / 2, 0.5), tf=15.0)


def cubic_oracle(p0, v0, p1, v1, tf):
    """Coefficients of the lecture's cubic from its 4×4 linear system."""
    a = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, tf, tf**2, tf**3], [0, 1, 2 * tf, 3 * tf**2]], dtype=float)
    return np.linalg.solve(a, [p0, v0, p1, v1])


def test_the_lecture_case_is_the_lectures_numbers():
    assert (nh.LECTURE_START, nh.LECTURE_GOAL, nh.LECTURE_TF) == (LECTURE["start"], LECTURE["goal"], LECTURE["tf"])
    plan = nh.plan_flat(nh.LECTURE_START, nh.LECTURE_GOAL, nh.LECTURE_TF)
    ends = plan.sample([0.0, nh.LECTURE_TF])
    assert np.allclose([ends.x, ends.y, ends.v], [[0, 5], [0, 5], [0.5, 0.5]], atol=1e-12)


def test_lecture_cubic_matches_the_linear_system(rng):
    for _ in range(50):
        start = (*rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 1.5))
        goal = (*rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 1.5))
        tf = rng.uniform(5, 20)
        try:
            plan = nh.plan_flat(start, goal, tf, basis="cubic")
        except nh.InfeasibleError:
            continue
        t = np.linspace(0, tf, 101)
        s = plan.sample(t)
        cx = cubic_oracle(start[0], start[3] * math.cos(start[2]), goal[0], goal[3] * math.cos(goal[2]), tf)
        cy = cubic_oracle(start[1], start[3] * math.sin(start[2]), goal[1], goal[3] * math.sin(goal[2]), tf)
        np.testing.assert_allclose(s.x, np.polyval(cx[::-1], t), atol=1e-9)
        np.testing.assert_allclose(s.y, np.polyval(cy[::-1], t), atol=1e-9)
        xd, yd = np.polyval(np.polyder(cx[::-1]), t), np.polyval(np.polyder(cy[::-1]), t)
        xdd, ydd = np.polyval(np.polyder(cx[::-1], 2), t), np.polyval(np.polyder(cy[::-1], 2), t)
        np.testing.assert_allclose(s.v, np.hypot(xd, yd), atol=1e-9)
        np.testing.assert_allclose(s.omega, (xd * ydd - yd * xdd) / (xd**2 + yd**2), atol=1e-8)
        np.testing.assert_allclose(s.xdd, xdd, atol=1e-9)


def test_rest_to_rest_keeps_the_prescribed_headings():
    plan = nh.plan_flat((0, 0, math.pi / 2, 0), (3, 2, -math.pi / 2, 0), 8.0)
    end = plan.sample([0.0, 8.0])
    np.testing.assert_allclose(end.v, 0.0, atol=1e-12)
    assert abs(nh.wrap_angle(end.theta[0] - math.pi / 2)) < 1e-9
    assert abs(nh.wrap_angle(end.theta[1] + math.pi / 2)) < 1e-9
    s = plan.sample(np.linspace(0, 8, 2001))
    # Finite everywhere but the curvature at the rest ends, where it is infinite (κ ~ s^(-1/2)
    # as the heading turns out of rest), never NaN.
    moving = s.v > 0
    assert not np.any(np.isnan(s.as_array()))
    assert np.all(np.isfinite(np.delete(s.as_array(), [8, 9], axis=1)))
    assert np.all(np.isfinite(s.kappa[moving])) and np.all(np.isfinite(s.dkappa_ds[moving]))
    assert np.max(np.abs(np.diff(s.theta))) < 0.05, "θ is continuous"


def test_westward_has_no_jump_and_velocity_agrees_with_heading():
    plan = nh.plan_flat((5, 0, -math.pi, 0.5), (0, 0, -math.pi, 0.5), 12.0)
    s = plan.sample(np.linspace(0, 12, 1201))
    assert np.max(np.abs(np.diff(s.theta))) < 1e-9
    np.testing.assert_allclose(s.xd, s.v * np.cos(s.theta), atol=1e-12)
    np.testing.assert_allclose(s.yd, s.v * np.sin(s.theta), atol=1e-12)
    # A westward S-curve that crosses ±π back and forth stays continuous too.
    plan = nh.plan_flat((5, 0, math.pi - 0.3, 0.5), (0, 0.5, -math.pi + 0.3, 0.5), 12.0)
    s = plan.sample(np.linspace(0, 12, 1201))
    assert np.max(np.abs(np.diff(s.theta))) < 0.05
    np.testing.assert_allclose(s.yd, s.v * np.sin(s.theta), atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(LECTURE, start=(float("nan"), 0, 0, 0.5)), "start.x=NaN must be finite"),
        (dict(LECTURE, goal=(5, 5, float("inf"), 0.5)), "goal.theta=inf must be finite"),
        (dict(LECTURE, goal=(5, 5, 0, -0.5)), "goal.v=-0.5 must be >= 0 [m/s]"),
        (dict(LECTURE, tf=0.0), "tf=0.0 must be > 0 [s]"),
        (dict(LECTURE, tf=-3.0), "tf=-3.0 must be > 0 [s]"),
        (dict(LECTURE, tf=1e-300), "tf=1e-300 must be >= 2.659e-49 [s] for this start and goal (accelerations beyond "
                                   "1e98 m/s^2)"),
        (dict(LECTURE, start=(0, 0, 0)), "start has 3 values, expected 4: [x, y, theta, v]"),
        (dict(LECTURE, basis="septic"), "basis='septic' must be one of 'auto', 'cubic', 'quintic'"),
        (dict(LECTURE, rest_acceleration=0.0), "rest_acceleration=0.0 must be > 0 [m/s^2]"),
    ],
)
def test_bad_plan_inputs(kwargs, message):
    with pytest.raises(nh.InvalidInputError) as info:
        nh.plan_flat(**kwargs)
    assert str(info.value) == message
    assert isinstance(info.value, ValueError)


def test_bad_sample_times_and_shapes():
    plan = nh.plan_flat(**LECTURE)
    with pytest.raises(nh.InvalidInputError, match=r"^t\[1\]=15\.5 must be in \[0, 15\.0\] \[s\]$"):
        plan.sample([0.0, 15.5])
    with pytest.raises(nh.InvalidInputError, match=r"^t\[0\]=-0\.1 must be in \[0, 15\.0\] \[s\]$"):
        plan.sample(-0.1)
    with pytest.raises(nh.InvalidInputError, match=r"^t\[2\]=NaN must be finite$"):
        plan.sample([0.0, 1.0, float("nan")])
    with pytest.raises(nh.InvalidInputError, match=r"^t has shape \(2, 2\), expected a scalar or a 1-D array"):
        plan.sample(np.zeros((2, 2)))
    with pytest.raises(nh.InvalidInputError, match=r"^dt=0\.0 must be > 0 \[s\]$"):
        plan.table(0.0)
    # Steps so short that the run or the table would not fit in memory are refused, not allocated.
    too_many = "dt=1e-300 must be >= 1.500e-6 [s] (15.0 s in at most 10000000 steps)"
    for call in (plan.table, plan.open_loop, lambda dt: plan.to_csv(os.devnull, dt)):
        with pytest.raises(nh.InvalidInputError) as info:
            call(1e-300)
        assert str(info.value) == too_many


def test_cubic_at_rest_and_turning_in_place_are_refused():
    with pytest.raises(nh.InvalidInputError, match="leaves the heading free at rest; use the quintic basis"):
        nh.plan_flat((0, 0, 0, 0), (2, 0, 0, 1), 5.0, basis="cubic")
    with pytest.raises(nh.InfeasibleError, match="cannot turn in place"):
        nh.plan_flat((1, 1, 0, 0), (1, 1, 2.0, 0), 5.0)


def test_table_and_csv_round_trip(tmp_path):
    plan = nh.plan_flat(**LECTURE)
    path = plan.to_csv(tmp_path / "plan.csv", 0.1)
    data = np.genfromtxt(path, delimiter=",", names=True, skip_header=1)
    assert data.dtype.names == nh.FIELDS
    assert len(data) == 151
    np.testing.assert_allclose(data["t"], np.linspace(0, 15, 151), atol=1e-12)
    expected = plan.sample(data["t"])
    np.testing.assert_allclose(data["x"], expected.x, atol=1e-12)
    np.testing.assert_allclose(data["omega"], expected.omega, atol=1e-12)
    pq = pytest.importorskip("pyarrow.parquet")
    parquet = pq.read_table(plan.to_parquet(tmp_path / "plan.parquet", 0.1))
    assert parquet.column_names == list(nh.FIELDS) and parquet.schema.field("omega").metadata == {b"unit": b"rad/s"}
    assert np.array_equal(parquet.column("x").to_numpy(), plan.table(0.1).x)
