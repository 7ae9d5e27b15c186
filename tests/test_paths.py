"""Paths of the user's own (waypoints, curvature, composition, planned) and time scaling whose
bounds hold at every instant: closed forms, independent quadrature, dense checks."""

import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.nav import navigate
from nonholo.scenario import parse_scenario

ROBOT = nh.Robot(v_max=1.0, omega_max=0.6, a_max=0.5, omega_dot_max=0.3)
SLACK = 1e-6


def dense_bounds(result, robot, *, per_interval=200, a_lat_max=math.inf):
    """The largest |value|/bound of V, ω, a, ω̇, the wheel speeds and V·ω over `per_interval`
    samples of every knot interval of the law (in chunks, to bound memory)."""
    times = result.knot_times
    fractions = np.arange(per_interval) / per_interval
    worst = {}
    for start in range(0, len(times) - 1, 2000):
        t0, t1 = times[start:start + 2001][:-1], times[start:start + 2001][1:]
        t = (t0[:, None] + (t1 - t0)[:, None] * fractions).ravel()
        s = result.trajectory.sample(np.append(t, times[-1]) if start + 2001 >= len(times) else t)
        ratios = {"v_max": np.abs(s.v) / robot.v_max, "omega_max": np.abs(s.omega) / robot.omega_max,
                  "a_max": np.abs(s.a) / robot.a_max, "omega_dot_max": np.abs(s.omega_dot) / robot.omega_dot_max,
                  "a_lat_max": np.abs(s.v * s.omega) / a_lat_max}
        if robot.drive is not None:
            d = robot.drive
            rim = (np.abs(s.v) + 0.5 * d.track_width * np.abs(s.omega)) / d.wheel_radius
            ratios["wheel_speed_max"] = rim / d.wheel_speed_max
        for name, r in ratios.items():
            worst[name] = max(worst.get(name, 0.0), float(r.max()))
    return worst


def assert_bounds_hold(result, robot, **kwargs):
    assert result.certified, result.caveat
    worst = dense_bounds(result, robot, **kwargs)
    assert max(worst.values()) <= 1 + SLACK, worst


def random_waypoints(rng):
    points = np.cumsum(rng.uniform([0.5, -1.5], [2.0, 1.5], size=(int(rng.integers(3, 8)), 2)), axis=0)
    return nh.waypoint_path(points, headings=(float(rng.uniform(-1, 1)), None if rng.random() < 0.5 else 0.0))


def random_curvature(rng):
    s = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 2.0, size=int(rng.integers(2, 9))))])
    kappa = rng.uniform(-1.5, 1.5, size=len(s))
    jump = int(rng.integers(1, len(s)))  # a jump of κ at one knot
    return nh.curvature_path(np.insert(s, jump, s[jump]), np.insert(kappa, jump, -kappa[jump]))


@pytest.mark.parametrize("kind", ["waypoints", "curvature", "flat"])
def test_bounds_hold_at_every_instant_on_random_paths(kind):
    rng = np.random.default_rng({"waypoints": 1, "curvature": 2, "flat": 3}[kind])
    for _ in range(4):
        if kind == "waypoints":
            path = random_waypoints(rng)
        elif kind == "curvature":
            path = random_curvature(rng)
        else:
            goal = (*rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi), 0.0)
            path = nh.plan_flat((0, 0, 0, 0), goal, float(rng.uniform(8, 20))).path
        drive = nh.DiffDrive(wheel_radius=0.05, track_width=0.4, wheel_speed_max=20.0) if rng.random() < 0.5 else None
        robot = nh.Robot(v_max=float(rng.uniform(0.5, 1.5)), omega_max=0.6, a_max=0.5, omega_dot_max=0.3, drive=drive)
        result = path.time_optimal(robot)
        assert_bounds_hold(result, robot)
        # Within 0.1 % of the optimum, here the law at the knots of a 10× finer grid.
        fine = path.time_optimal(robot, hold="knots", grid=10 * len(result.knot_times), rounds=0)
        assert result.duration <= fine.duration * 1.001, (result.duration, fine.duration)


def motion_rates(result, samples=200_001):
    """|V|, |ω|, |a| and |ω̇| of the motion itself, by finite differences of the sampled positions
    and headings on a uniform clock (not the law's V, ω, a, ω̇ fields): a step of ω at a joint
    shows as an ω̇ of the step over the sampling period."""
    t = np.linspace(0.0, result.duration, samples)
    s = result.trajectory.sample(t)
    dt = t[1] - t[0]
    speed = np.hypot(np.diff(s.x), np.diff(s.y)) / dt
    turn = np.diff(s.theta) / dt
    return speed, turn, np.diff(speed) / dt, np.diff(turn) / dt


def composed_with_joints(rng):
    return (nh.line_path(float(rng.uniform(0.3, 2.0))) + nh.arc_path(float(rng.uniform(0.5, 2.0)), float(rng.uniform(-2, 2)))
            + nh.clothoid_path(float(rng.uniform(0.3, 2.0)), float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))))


@pytest.mark.parametrize("kind", ["composed", "curvature", "waypoints"])
def test_the_motion_holds_every_bound_across_the_paths_breakpoints(kind):
    """Where κ jumps at a joint and ω̇ is bounded, ω = κV must not step: the law rests there.
    Checked on the motion (finite differences across every breakpoint), and at every knot time
    every field of a sample comes from one side (ω̇ within its bound to rounding)."""
    rng = np.random.default_rng({"composed": 4, "curvature": 5, "waypoints": 6}[kind])
    make = {"composed": composed_with_joints, "curvature": random_curvature, "waypoints": random_waypoints}[kind]
    for _ in range(4):
        robot = nh.Robot(v_max=float(rng.uniform(0.5, 1.5)), omega_max=float(rng.uniform(0.4, 1.5)),
                         a_max=float(rng.uniform(0.3, 1.0)), omega_dot_max=float(rng.uniform(0.2, 1.0)))
        result = make(rng).time_optimal(robot)
        assert result.certified, result.caveat
        speed, turn, accel, turn_accel = motion_rates(result)
        # Differences of a smooth motion: within 1 % of each bound (the sampling's own error).
        assert speed.max() <= robot.v_max * 1.01 and np.abs(turn).max() <= robot.omega_max * 1.01
        assert np.abs(accel).max() <= robot.a_max * 1.01, np.abs(accel).max()
        assert np.abs(turn_accel).max() <= robot.omega_dot_max * 1.01, np.abs(turn_accel).max()
        at_knots = result.trajectory.sample(result.knot_times)
        assert np.abs(at_knots.omega_dot).max() <= robot.omega_dot_max * (1 + 1e-9)
        assert np.abs(at_knots.a).max() <= robot.a_max * (1 + 1e-9)


def test_every_field_of_a_sample_at_a_knot_comes_from_one_side():
    """A κ(s) table of 240 pieces (the README's S-curve), where κ′ jumps at every breakpoint:
    the breakpoints are knots of the law, so that a sample at a knot takes the path's rates
    and the law's ü from the same interval (a uniform knot left beside a breakpoint mixed
    them: ω̇ up to 1.05× its bound at 5 knots)."""
    s = np.linspace(0, 12, 241)
    path = nh.curvature_path(s, 0.8 * np.sin(2 * np.pi * s / 6), start=(0, 0, 0))
    result = path.time_optimal(ROBOT, v_start=0.0, v_end=0.0, a_lat_max=0.4)
    at_knots = result.trajectory.sample(result.knot_times)
    assert np.abs(at_knots.omega_dot).max() <= ROBOT.omega_dot_max * (1 + 1e-9)
    assert np.abs(at_knots.v * at_knots.omega).max() <= 0.4 * (1 + 1e-9)


def test_a_law_rests_at_a_joint_where_the_curvature_jumps():
    """A line joined to an arc under a bounded ω̇: V = 0 at the joint (2 m along), and only
    there; with ω̇ unbounded the law crosses the joint at speed."""
    path = nh.line_path(2) + nh.arc_path(1.5, math.pi / 2)
    result = path.time_optimal(ROBOT)
    joint = np.interp(2.0, result.arc_length, result.knot_times)
    assert result.trajectory.sample([joint]).v[0] == pytest.approx(0.0, abs=1e-9)
    assert "omega_dot_max" in result.active
    free = path.time_optimal(nh.Robot(v_max=1, omega_max=0.6, a_max=0.5, omega_dot_max=math.inf))
    crossing = free.trajectory.sample([np.interp(2.0, free.arc_length, free.knot_times)]).v[0]
    assert crossing == pytest.approx(0.6 * 1.5, rel=1e-6)  # at the arc's cap ω_max·R


@pytest.mark.parametrize("name", ["office", "maze", "parking"])
def test_bounds_hold_on_the_planners_splines(name):
    starts = {"office": ((1.0, 1.0, 0.0), (14.0, 8.0, 0.0)), "maze": ((1.0, 1.0, 1.5708), (9.0, 9.0, 1.5708)),
              "parking": ((1.0, 1.0, 0.0), (2.9, 6.6, 1.5708))}
    start, goal = starts[name]
    scenario = parse_scenario(f'map="{name}"\nstart={list(start)}\ngoal={list(goal)}\n')
    path = navigate(scenario).plans[0].reference.path
    result = path.time_optimal(ROBOT)
    assert_bounds_hold(result, ROBOT)


def test_the_office_spline_holds_its_turn_acceleration():
    """The planner's spline on the office map, whose κ′ jumps at every waypoint: ω̇ ≤ 0.3."""
    scenario = parse_scenario('map="office"\nstart=[1.0,1.0,0.0]\ngoal=[14.0,8.0,0.0]\n')
    path = navigate(scenario).plans[0].reference.path
    result = path.time_optimal(ROBOT)
    worst = dense_bounds(result, ROBOT)
    assert worst["omega_dot_max"] <= 1 + SLACK and "omega_dot_max" in result.active, worst


def test_closed_forms_on_a_line_an_arc_and_a_clothoid():
    line = nh.line_path(10.0, start=(1.0, 2.0, 0.7))
    # Trapezoid: 10 m at 1 m/s with 0.5 m/s² from and to rest.
    assert line.time_optimal(ROBOT).duration == pytest.approx(10.0 + 2.0, rel=1e-9)
    # An arc of R = 2: V ≤ min(1, 0.6·2) = 1, a ≤ min(0.5, 0.3·2) = 0.5, 3 rad: 6 m.
    arc = nh.arc_path(2.0, 3.0)
    assert arc.time_optimal(ROBOT).duration == pytest.approx(6.0 / 1.0 + 1.0 / 0.5, rel=1e-9)
    # A clothoid from κ = 0 to κ1 under V and ω alone, entered and left at the caps: the law is
    # V(s) = min(v_max, ω_max/κ(s)), T = s*/v + κ1(L² − s*²)/(2Lω) with s* = ωL/(vκ1).
    length, kappa1, v, w = 8.0, 1.5, 1.0, 0.6
    free = nh.Robot(v_max=v, omega_max=w, a_max=math.inf, omega_dot_max=math.inf)
    switch = w * length / (v * kappa1)
    expected = switch / v + kappa1 * (length**2 - switch**2) / (2 * length * w)
    clothoid = nh.clothoid_path(length, 0.0, kappa1)
    result = clothoid.time_optimal(free, v_start=v, v_end=w / kappa1, tolerance=1e-5, rounds=4)
    assert result.duration == pytest.approx(expected, rel=1e-5)
    assert result.duration >= expected * (1 - 1e-9), "holding the bounds everywhere is never faster than the optimum"


def test_a_lateral_acceleration_bound_on_an_arc():
    # V²/R ≤ a_lat on R = 2 with a_lat = 0.32: V ≤ 0.8 m/s.
    arc = nh.arc_path(2.0, 3.0)
    robot = ROBOT.replace(omega_max=math.inf, omega_dot_max=math.inf)
    result = arc.time_optimal(robot, a_lat_max=0.32)
    assert result.duration == pytest.approx(6.0 / 0.8 + 0.8 / 0.5, rel=1e-9)
    assert "a_lat_max" in result.active
    assert_bounds_hold(result, robot, a_lat_max=0.32)


def test_a_curvature_path_ends_where_a_fine_quadrature_says():
    """The S-curve κ(s) = 0.8 sin(2πs/6) over 12 m, tabulated at 601 arc lengths (κ linear in
    between): θ(s) exact, x and y by composite Simpson on 2·10⁶ intervals, independently."""
    s = np.linspace(0.0, 12.0, 601)
    kappa = 0.8 * np.sin(2 * np.pi * s / 6)
    path = nh.curvature_path(s, kappa, start=(1.0, -2.0, 0.3))
    fine = np.linspace(0.0, 12.0, 2_000_001)
    k = np.searchsorted(s, fine, side="right").clip(1, len(s) - 1) - 1
    tau = fine - s[k]
    slope = np.diff(kappa) / np.diff(s)
    theta_knots = 0.3 + np.concatenate([[0.0], np.cumsum(kappa[:-1] * np.diff(s) + 0.5 * slope * np.diff(s) ** 2)])
    theta = theta_knots[k] + kappa[k] * tau + 0.5 * slope[k] * tau**2
    h = fine[1] - fine[0]
    weights = np.ones_like(fine)
    weights[1:-1:2], weights[2:-1:2] = 4, 2
    x, y = 1.0 + h / 3 * weights @ np.cos(theta), -2.0 + h / 3 * weights @ np.sin(theta)
    end = path.geometry([12.0])
    assert abs(end.x[0] - x) < 1e-9 and abs(end.y[0] - y) < 1e-9, (end.x[0] - x, end.y[0] - y)
    assert end.theta[0] == pytest.approx(theta[-1], abs=1e-12)
    g = path.geometry(s)
    np.testing.assert_allclose(g.kappa, kappa, atol=1e-12)


def test_a_waypoint_spline_passes_through_its_points_with_its_headings():
    points = np.array([(0.0, 0.0), (2.0, 1.0), (4.0, -0.5), (6.0, 2.0)])
    path = nh.waypoint_path(points, headings=(0.5, -1.0))
    chords = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    # The parameter is chord length; the geometry is sampled by arc length, so go through the
    # arc length at each waypoint: the nearest sample on a fine table.
    s = np.linspace(0, path.length, 200001)
    g = path.geometry(s)
    for p in points:
        assert np.hypot(g.x - p[0], g.y - p[1]).min() < 1e-4
    assert g.theta[0] == pytest.approx(0.5, abs=1e-12) and g.theta[-1] == pytest.approx(-1.0, abs=1e-9)
    assert path.length > chords[-1]
    # C²: the curvature is continuous, changing between samples by no more than its derivative
    # allows (dκ/ds jumps at the waypoints, κ does not).
    step = s[1] - s[0]
    slope = np.maximum(np.abs(g.dkappa_ds[:-1]), np.abs(g.dkappa_ds[1:]))
    assert np.all(np.abs(np.diff(g.kappa)) <= 1.01 * slope * step + 1e-12)
    free = nh.waypoint_path(points)
    assert free.geometry([0.0]).kappa[0] == pytest.approx(0.0, abs=1e-12), "a free end has no curvature"


def test_paths_compose_and_composition_is_refused_where_it_cannot_be():
    path = nh.line_path(2.0) + nh.arc_path(1.0, math.pi / 2) + nh.clothoid_path(2.0, 1.0, 0.0)
    same = nh.compose([nh.line_path(2.0), nh.arc_path(1.0, math.pi / 2), nh.clothoid_path(2.0, 1.0, 0.0)])
    assert path.length == pytest.approx(2.0 + math.pi / 2 + 2.0, rel=1e-12)
    g, h = path.geometry([path.length]), same.geometry([same.length])
    assert (g.x[0], g.y[0], g.theta[0]) == (h.x[0], h.y[0], h.theta[0])
    joint = path.geometry([2.0 + math.pi / 2])  # end of the arc: centre (2, 1), radius 1
    assert joint.x[0] == pytest.approx(3.0, abs=1e-12) and joint.y[0] == pytest.approx(1.0, abs=1e-12)
    # The clothoid turns by (1 + 0)/2·2 = 1 rad more.
    assert g.theta[0] == pytest.approx(math.pi / 2 + 1.0, abs=1e-12)
    spline = nh.waypoint_path([(0, 0), (1, 1)])
    with pytest.raises(nh.InvalidInputError, match="only curvature paths"):
        nh.line_path(1.0) + spline


def test_a_planned_path_clears_the_map_and_joins_the_poses():
    from nonholo.maps import builtin_map

    path = nh.plan_path("office", (1.0, 1.0, 0.0), (14.0, 8.0, 0.0), clearance=0.25)
    g = path.geometry(np.linspace(0, path.length, 4001))
    assert (g.x[0], g.y[0], g.theta[0]) == pytest.approx((1.0, 1.0, 0.0), abs=1e-9)
    assert (g.x[-1], g.y[-1]) == pytest.approx((14.0, 8.0), abs=1e-9)
    free = builtin_map("office").grid.inflated(0.25)
    cells = free.cells()
    for x, y in zip(g.x, g.y, strict=True):
        col, row = free.cell_of(float(x), float(y))
        assert cells[row, col] == 0, (x, y)
    with pytest.raises(nh.InvalidInputError, match=r"start=\(1.0, 1.0\) must be in free space"):
        nh.plan_path("office", (1.0, 1.0, 0.0), (14.0, 8.0, 0.0), clearance=1.5)


def test_a_users_path_is_tracked_and_simulated_like_any_reference():
    path = nh.waypoint_path([(0, 0), (2, 1), (4, 0), (6, 1)], headings=(0.0, 0.0))
    # Timed within half the robot's bounds: the other half is the tracker's, to correct errors.
    timing = nh.Robot(v_max=0.5, omega_max=0.3, a_max=0.25, omega_dot_max=0.15)
    reference = path.time_optimal(timing).trajectory
    result = nh.simulate(nh.KanayamaTracker(reference, robot=ROBOT), initial=(0.0, 0.0, 0.0, 0.0),
                         reference=reference, period=0.02)
    assert result.metrics.final_position_error < 0.02
    assert np.all(np.abs(result.limited[:, 0]) <= ROBOT.v_max + 1e-12)


@pytest.mark.parametrize(
    ("make", "error", "message"),
    [
        (lambda: nh.waypoint_path([(0, 0)]), nh.InvalidInputError, "points=1 must be >= 2 waypoints"),
        (lambda: nh.waypoint_path([(0, 0), (0, 0)]), nh.InfeasibleError, "two consecutive waypoints coincide at (0.0, 0.0)"),
        (lambda: nh.waypoint_path([(0, 0), (1, math.nan)]), nh.InvalidInputError, "points[1][1]=NaN must be finite"),
        (lambda: nh.waypoint_path([(0, 0, 1)]), nh.InvalidInputError, "points=[(0, 0, 1)] must be a sequence of (x, y) pairs"),
        (lambda: nh.waypoint_path([(0, 0), (1, 0)], headings=(1.0,)), nh.InvalidInputError,
         "headings=(1.0,) must be (start, goal) headings [rad], each or None"),
        (lambda: nh.curvature_path([0, 1], [0]), nh.InvalidInputError,
         "kappa=1 values for 2 arc lengths must be one curvature per arc length, at least 2"),
        (lambda: nh.curvature_path([0, 2, 1], [0, 0, 0]), nh.InvalidInputError, "s[2]=1.0 must be >= s[1]=2.0 [m]"),
        (lambda: nh.arc_path(0.0, 1.0), nh.InvalidInputError, "radius=0.0 must be > 0 [m]"),
        (lambda: nh.arc_path(1.0, 0.0), nh.InvalidInputError, "angle=0.0 must be finite and != 0 [rad]"),
        (lambda: nh.line_path(1.0).geometry([2.0]), nh.InvalidInputError, "s[0]=2.0 must be in [0, 1.0] [m]"),
        (lambda: nh.plan_path("moon", (0, 0, 0), (1, 1, 0), clearance=0.1), nh.InvalidInputError, None),
    ],
)
def test_bad_paths_say_what_is_wrong(make, error, message):
    with pytest.raises(error) as info:
        make()
    if message is not None:
        assert str(info.value) == message


def test_a_spline_that_doubles_back_is_refused():
    """Waypoints that reverse along a line make a cusp (S′ = 0, the heading flips): a unicycle
    would have to stop and turn in place, so the spline is refused by name."""
    with pytest.raises(nh.InfeasibleError, match="the spline through the waypoints stops or doubles back near"):
        nh.waypoint_path([(0.0, 0.0), (0.0, 2.0), (0.0, 1.0)])
    assert nh.waypoint_path([(0.0, 0.0), (0.0, 2.0), (1.0, 1.0)]).length > 2.0
