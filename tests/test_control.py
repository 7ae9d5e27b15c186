"""Controllers and the simulator from Python: a user's controller, independent oracles, the
switch, and pinned errors."""

import inspect
import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.scenario import PARK
from nonholo.suite import ROBOT, TIMING

FREE = nh.Robot(v_max=math.inf, omega_max=math.inf, a_max=math.inf, omega_dot_max=math.inf)
"""A robot without bounds: the laws' own commands."""


@pytest.fixture(scope="module")
def optimal():
    plan = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)
    return plan.time_optimal(TIMING).trajectory


def before_the_end(run, reference):
    """The largest distance to the reference before its last half second: a reference that ends
    in motion is followed by its final pose at rest, a stop no bounded acceleration makes, and
    the MPC (10 steps of 0.05 s) sees it coming and slows down within its horizon."""
    return run.position_error[run.t <= reference.duration - 0.5].max()


def test_trackers_follow_the_time_optimal_lecture_reference_within_a_centimetre(optimal):
    for name in ("flatness", "lqr", "kanayama", "mpc"):
        run = nh.simulate(nh.TRACKERS[name](optimal, robot=ROBOT), reference=optimal, period=0.01)
        assert before_the_end(run, optimal) < 0.01 and run.metrics.max_position_error < 0.03, name
        assert run.position_error.max() == pytest.approx(run.metrics.max_position_error, rel=1e-9)
    pursuit = nh.PurePursuitTracker(optimal, lookahead=0.05, lookahead_time=0.1, kv=2.0, robot=ROBOT)
    assert nh.simulate(pursuit, reference=optimal, period=0.01).metrics.max_position_error < 0.01


def test_a_python_controller_runs_in_the_simulator():
    class Circle:
        resets = 0

        def command(self, t, state):
            return 0.5, 0.25

        def reset(self):
            Circle.resets += 1

    run = nh.simulate(Circle(), initial=(0, 0, 0, 0), duration=4.0, period=0.1, robot=FREE)
    assert Circle.resets == 1
    # Exact integration of a constant (V, ω) = (0.5, 0.25): the circle of radius 2.
    expected = (2 * math.sin(0.25 * 4.0), 2 * (1 - math.cos(0.25 * 4.0)))
    assert run.states[-1, :2] == pytest.approx(expected, abs=1e-12)

    class Broken(Circle):
        def command(self, t, state):
            raise ZeroDivisionError("user bug")

    with pytest.raises(ZeroDivisionError, match="user bug"):
        nh.simulate(Broken(), initial=(0, 0, 0, 0), duration=1.0)


def test_noise_is_seeded_and_saturation_is_reported(optimal):
    slow = ROBOT.replace(v_max=0.45)  # slower than the reference
    kwargs = dict(reference=optimal, input_noise=(0.05, 0.1), measurement_noise=(0.01, 0.01, 0.02, 0.02))
    a = nh.simulate(nh.FlatnessTracker(optimal, robot=slow), seed=4, **kwargs)
    b = nh.simulate(nh.FlatnessTracker(optimal, robot=slow), seed=4, **kwargs)
    c = nh.simulate(nh.FlatnessTracker(optimal, robot=slow), seed=5, **kwargs)
    np.testing.assert_array_equal(a.states, b.states)
    assert not np.array_equal(a.states, c.states)
    assert np.all(np.abs(a.limited[:, 0]) <= 0.45) and np.all(np.abs(a.commands[:, 0]) <= 0.45)
    # The input noise is a disturbance on the limited command: the motion's speed is exactly it.
    np.testing.assert_allclose(a.states[1:, 3], a.applied[:-1, 0], rtol=0, atol=1e-15)
    assert 0 < a.metrics.saturated_fraction == pytest.approx(a.saturated.mean())


def test_delay_shifts_the_applied_command():
    class Step:
        def command(self, t, state):
            return (1.0, 0.0) if t >= 0.5 else (0.0, 0.0)

        def reset(self):
            pass

    run = nh.simulate(Step(), initial=(0, 0, 0, 0), duration=2.0, period=0.1, delay=3)
    first = run.t[np.argmax(run.applied[:, 0] > 0)]
    assert first == pytest.approx(0.5 + 0.3)


def test_posture_lyapunov_never_increases_and_parks():
    goal = (2.0, -1.0, 1.0)
    # Saturated by one factor (the default robot's |V| ≤ 0.5, |ω| ≤ 1), the law keeps L̇ ≤ 0;
    # rate limits would not (they change V and ω by different factors), so this robot has none.
    robot = nh.Robot(a_max=math.inf, omega_dot_max=math.inf)
    park = nh.PostureRegulator(goal, k1=0.8, k2=1.5, k3=1.0, robot=robot)
    for start in [(0, 0, 0, 0), (4, -1, 1.0, 0), (2, 1, 1.0, 0), (2.0, -3.0, -2.0, 0)]:
        run = nh.simulate(park, initial=start, goal=goal, duration=40.0, period=0.005, stop_at_goal=(0.01, 0.02))
        lyapunov = park.lyapunov(run.states)
        assert np.all(np.diff(lyapunov) <= 1e-6)
        assert np.all(np.abs(run.commands) <= (0.5, 1.0))
        # From 2 m or more away the law asks k1·ρ ≥ 1.6 m/s: the saturation is active.
        assert np.abs(run.commands[:, 0]).max() == pytest.approx(0.5)
        assert run.stopped_at_goal and run.metrics.final_position_error < 0.01
        rho, alpha, delta = park.polar(run.states[:1])[0]
        assert rho == pytest.approx(math.dist(start[:2], goal[:2]))
    assert park.command(0.0, (*goal, 0.0)) == (0.0, 0.0)


def test_track_then_park_under_noise_ends_at_the_goal(optimal):
    tolerance = (0.02, 0.03)
    switch = nh.TrackThenPark(nh.FlatnessTracker(optimal), nh.PostureRegulator((5, 5, -math.pi / 2)), handover_time=0.5,
                              tolerance=tolerance)
    run = nh.simulate(switch, reference=optimal, duration=optimal.duration + 30, input_noise=(0.01, 0.02), seed=2,
                      stop_at_goal=tolerance)
    assert run.stopped_at_goal
    assert run.metrics.final_position_error < 0.02 and run.metrics.final_heading_error < 0.03
    # The modes go track → park (→ align), never back to tracking.
    first = {mode: run.modes.index(mode) for mode in set(run.modes)}
    assert run.modes[0] == "track" and first["park"] > 0 and "track" not in run.modes[first["park"]:]


@pytest.mark.parametrize(
    ("t", "state", "message"),
    [
        (1.0, (float("nan"), 0, 0, 0), "state[0]=NaN must be finite"),
        (1.0, (0, 0, float("inf"), 0), "state[2]=inf must be finite"),
        (float("nan"), (0, 0, 0, 0), "t=NaN must be finite"),
        (1.0, (0, 0, 0), "state has 3 values, expected 4: [x, y, theta, v]"),
    ],
)
def test_a_command_for_a_non_finite_or_short_state_is_refused(optimal, t, state, message):
    for controller in (nh.FlatnessTracker(optimal), nh.MpcTracker(optimal), nh.PostureRegulator((5, 5, 0))):
        with pytest.raises(nh.InvalidInputError) as info:
            controller.command(t, state)
        assert str(info.value) == message


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda r: nh.FlatnessTracker(r, kpx=-1.0), "kpx=-1.0 must be finite and > 0"),
        (lambda r: nh.FlatnessTracker.from_damping(r, zeta=float("nan"), omega_n=1.0), "zeta=NaN must be finite and > 0"),
        (lambda r: nh.KanayamaTracker(r, ky=0.0), "ky=0.0 must be finite and > 0"),
        (lambda r: nh.MpcTracker(r, horizon=0), "horizon=0 must be >= 1 [control periods]"),
        (lambda r: nh.MpcTracker(r, horizon=-3), "horizon=-3 must be an integer >= 1"),
        (lambda r: nh.MpcTracker(r, horizon=1001), "horizon=1001 must be <= 1000 [control periods]"),
        (lambda r: nh.MpcTracker(r, max_iterations=0), "max_iterations=0 must be >= 1 [iterations]"),
        (lambda r: nh.MpcTracker(r, max_iterations=2.5), "max_iterations=2.5 must be an integer >= 1"),
        (lambda r: nh.MpcTracker(r, time_limit=0.0), "time_limit=0.0 must be > 0 [s] (inf for no bound)"),
        (lambda r: nh.MpcTracker(r, time_limit=float("nan")), "time_limit=NaN must be > 0 [s] (inf for no bound)"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, seed=-1), "seed=-1 must be an integer >= 0"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, seed=2**64), "seed=18446744073709551616 must be <= "
                                                                               "18446744073709551615"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, delay=1.5), "delay=1.5 must be an integer >= 0"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, duration=1.0, delay=10**9),
         "delay=1000000000 must be <= 50 [control periods] (the run's)"),
        (lambda r: nh.LqrTracker(r, q=(1.0, -1.0, 1.0)), "q[1]=-1.0 must be finite and > 0"),
        (lambda r: nh.LqrTracker(r, q=(1.0, 1.0)), "q=(1.0, 1.0) must be a list of 3 numbers"),
        (lambda r: nh.MpcTracker(r, r=(1.0, 1.0, 1.0)), "r=(1.0, 1.0, 1.0) must be a list of 2 numbers"),
        (lambda r: nh.PostureRegulator((5.0, 5.0)).command(0.0, (0, 0, 0, 0)), "goal has 2 values, expected 3: [x, y, theta]"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, initial=(0, 0, 0)),
         "initial has 3 values, expected 4: [x, y, theta, v]"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, input_noise=(0.1,)),
         "input_noise has 1 value, expected 2: [sigma_v, sigma_omega]"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, goal=(5, 5, 0), stop_at_goal=(0.1, 0.1, 0.1)),
         "stop_at_goal has 3 values, expected 2: [position, heading]"),
        (lambda r: nh.PurePursuitTracker(r, lookahead=0.0), "lookahead=0.0 must be finite and > 0"),
        (lambda r: nh.PostureRegulator((0, 0, 0), k3=-2.0), "k3=-2.0 must be finite and > 0"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, period=0.0), "period=0.0 must be > 0 [s]"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, duration=1e300),
         "period=0.02 must be >= 1.000e293 [s] (1e300 s in at most 10000000 steps)"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, period=100.0, duration=50.0),
         "period=100.0 must be <= duration=50.0 [s]"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, initial=(0, 0, float("nan"), 0)),
         "initial[2]=NaN must be finite"),
        (lambda r: nh.Robot(v_max=-1.0), "v_max=-1.0 must be > 0 [m/s] (inf for no bound)"),
        (lambda r: nh.Robot(omega_dot_max=float("nan")), "omega_dot_max=NaN must be > 0 [rad/s^2] (inf for no bound)"),
        (lambda r: nh.Robot(radius=0.0), "radius=0.0 must be > 0 [m]"),
        (lambda r: nh.FlatnessTracker(r, robot=nh.Robot(omega_max=math.inf)),
         "omega_max=inf must be finite [rad/s] for the flatness tracker (det J = V vanishes at rest: only omega_max "
         "bounds the turn)"),
        (lambda r: nh.simulate(nh.FlatnessTracker(r), reference=r, robot=ROBOT),
         "robot=Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0, radius=0.2, drive=None) differs from the "
         "controller's Robot(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0, radius=0.2, drive=None): a native "
         "controller runs on the robot it was built for"),
        (lambda r: nh.TrackThenPark(nh.FlatnessTracker(r), nh.PostureRegulator((0, 0, 0), robot=ROBOT)),
         "park is for Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0, radius=0.2, drive=None), must be for "
         "the tracker's robot Robot(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0, radius=0.2, drive=None)"),
        (lambda r: nh.FlatnessTracker(r, robot="fast"), "robot must be a nonholo.Robot, got str"),
    ],
)
def test_bad_settings_are_refused(optimal, build, message):
    with pytest.raises(nh.InvalidInputError) as info:
        build(optimal)
    assert str(info.value) == message


def test_a_reference_of_the_wrong_kind_is_refused():
    with pytest.raises(nh.InvalidInputError, match=r"^tracker must be one of nonholo's trackers \[.*\], got PostureRegulator$"):
        nh.TrackThenPark(nh.PostureRegulator((0, 0, 0)), nh.PostureRegulator((0, 0, 0)))
    with pytest.raises(nh.InvalidInputError, match="^reference must be a nonholo.Trajectory, got str$"):
        nh.FlatnessTracker("not a trajectory")  # type: ignore[arg-type]


def test_pure_pursuit_matches_the_arc_formula():
    # On a straight reference the target is the reference point lookahead_time ahead (it is
    # farther than the lookahead distance): κ = 2·y/ℓ² in the robot frame, V = V_d + kv·e_x.
    reference = nh.line((0.0, 0.0, 0.0), length=20.0, speed=0.5)
    pursuit = nh.PurePursuitTracker(reference, lookahead=0.1, lookahead_time=2.0, kv=1.5, robot=FREE)
    rng = np.random.default_rng(7)
    for _ in range(200):
        t = rng.uniform(0, 8)
        x, y, theta = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)
        v, omega = pursuit.command(t, (x, y, theta, 0.5))
        c, s = math.cos(theta), math.sin(theta)
        now, target = 0.5 * t, 0.5 * (t + 2.0)
        ex = c * (now - x) + s * (0.0 - y)
        tx, ty = c * (target - x) + s * (0.0 - y), -s * (target - x) + c * (0.0 - y)
        expected_v = 0.5 + 1.5 * ex
        assert v == pytest.approx(expected_v, abs=1e-12)
        assert omega == pytest.approx(2 * ty / (tx**2 + ty**2) * expected_v, abs=1e-12)


def test_regulated_pure_pursuit_matches_its_laws():
    """Macenski et al. (2023) on a straight reference, from an independent reading: the target
    is the first reference point from t on (in steps of 0.02 s) at least ℓ = clamp(|V|·0.4,
    0.1, 0.5) away; beyond 0.785 rad off the heading α it turns in place at omega_max, or
    √(2 omega_dot_max |α|) if less (here omega_dot_max = 3 rad/s²); otherwise
    κ = 2y/ℓ², V = V_d + kv·e_x scaled by R/min_radius on an arc tighter than min_radius (not
    below min_speed), ω = κV."""
    reference = nh.line((0.0, 0.0, 0.0), length=20.0, speed=0.5)
    settings = dict(lookahead_time=0.4, min_lookahead=0.1, max_lookahead=0.5, min_radius=0.6, min_speed=0.2,
                    rotate_angle=0.785, kv=1.5)
    robot = nh.Robot(v_max=math.inf, omega_max=2.0, a_max=math.inf, omega_dot_max=3.0)
    tracker = nh.RegulatedPurePursuitTracker(reference, robot=robot, **settings)
    rng = np.random.default_rng(8)
    turned = regulated = 0
    for _ in range(400):
        t = rng.uniform(0, 8)
        x, y, theta, speed = rng.uniform(0, 4), rng.uniform(-0.6, 0.6), rng.uniform(-1.5, 1.5), rng.uniform(-0.2, 1.5)
        v, omega = tracker.command(t, (x, y, theta, speed))
        c, s = math.cos(theta), math.sin(theta)
        lookahead = min(max(abs(speed) * 0.4, 0.1), 0.5)
        k = 0
        while math.hypot(0.5 * (t + 0.02 * k) - x, y) < lookahead:
            k += 1
        px = 0.5 * (t + 0.02 * k)
        tx, ty = c * (px - x) - s * y, -s * (px - x) - c * y
        bearing = math.atan2(ty, tx)
        if abs(bearing) > 0.785:
            turned += 1
            assert v == 0.0 and omega == pytest.approx(math.copysign(min(2.0, math.sqrt(6.0 * abs(bearing))), ty))
            continue
        kappa = 2 * ty / (tx**2 + ty**2)
        expected = 0.5 + 1.5 * (c * (0.5 * t - x) - s * y)
        if 1 / abs(kappa) < 0.6:
            regulated += 1
            expected = max(expected / abs(kappa) / 0.6, min(expected, 0.2))
        # Within the robot: |ω| ≤ 2 (its V is unbounded).
        assert v == pytest.approx(expected * min(1.0, 2.0 / abs(kappa * expected)), abs=1e-12)
        assert omega == pytest.approx(math.copysign(min(abs(kappa * expected), 2.0), kappa * expected), abs=1e-12)
    assert turned > 40 and regulated > 10, (turned, regulated)


def test_regulated_pure_pursuit_catches_up_where_pure_pursuit_trails(optimal):
    """The issue's case: the lecture's time-optimal reference, from 25 cm to the left and
    0.4 rad off, on the suite's robot. Pure pursuit never catches up (it trails by 44 cm); the
    regulated one's longitudinal term and regulation bring it within 2 cm."""
    from nonholo.suite import ROBOT

    s = optimal.sample([0.0])
    theta = float(s.theta[0])
    start = (float(s.x[0]) - 0.25 * math.sin(theta), float(s.y[0]) + 0.25 * math.cos(theta), theta + 0.4, 0.0)
    plain = nh.simulate(nh.PurePursuitTracker(optimal, robot=ROBOT), reference=optimal, initial=start)
    regulated = nh.simulate(nh.RegulatedPurePursuitTracker(optimal, robot=ROBOT), reference=optimal, initial=start)
    late = regulated.t > 5.0
    assert plain.metrics.rms_position_error > 0.4 and plain.position_error[plain.t > 5.0].mean() > 0.4
    assert regulated.metrics.rms_position_error < 0.12 and regulated.position_error[late].max() < 0.02


def test_regulated_pure_pursuit_turns_toward_a_reference_behind_it_first():
    reference = nh.line((0.0, 0.0, 0.0), length=6.0, speed=0.5)
    from nonholo.suite import ROBOT

    run = nh.simulate(nh.RegulatedPurePursuitTracker(reference, robot=ROBOT), reference=reference,
                      initial=(0.0, 0.0, math.pi, 0.0))
    # At first it stands and turns (V commanded 0, ω at the bound), then it drives the line.
    assert np.all(run.commands[:5, 0] == 0.0) and np.all(np.abs(run.commands[:5, 1]) == ROBOT.omega_max)
    assert run.metrics.final_position_error < 0.05


def test_every_tracker_follows_the_whole_suite_within_a_centimetre():
    from nonholo.suite import references

    for ref_name, reference in references().items():
        for name, tracker in nh.TRACKERS.items():
            run = nh.simulate(tracker(reference, robot=ROBOT), reference=reference, period=0.02)
            assert before_the_end(run, reference) < 0.01, (ref_name, name, run.metrics.max_position_error)
            assert run.metrics.max_position_error < 0.03, (ref_name, name, run.metrics.max_position_error)


def test_each_class_takes_its_trackers_fields_from_the_core():
    """A tracker class's keywords are its core fields with their defaults, in order, and its
    docstring lists them; a tracker built without settings is the one built with every
    default given (the same commands), and a setting the tracker lacks is refused by name."""
    reference = nh.line((0.0, 0.0, 0.0), length=3.0, speed=0.5)
    assert list(nh.TRACKERS) == list(nh._core.TRACKERS)
    for kind, cls in nh.TRACKERS.items():
        fields = nh._core.TRACKERS[kind].fields
        parameters = inspect.signature(cls).parameters
        assert list(parameters) == ["reference", *(f.name for f in fields), "robot"]
        assert all(parameters[f.name].default == f.default for f in fields)
        assert all(f"{f.name}" in cls.__doc__ for f in fields)
        explicit = cls(reference, **{f.name: f.default for f in fields})
        assert cls(reference).command(1.0, (0.1, 0.05, 0.1, 0.4)) == explicit.command(1.0, (0.1, 0.05, 0.1, 0.4))
        with pytest.raises(nh.InvalidInputError, match=f"^setting='wheels' must be one of {', '.join(f.name for f in fields)}$"):
            cls(reference, wheels=1.0)
    assert PARK == {f.name: f.default for f in nh._core.PARK_FIELDS}
    assert list(inspect.signature(nh.PostureRegulator).parameters) == ["goal", "k1", "k2", "k3", "robot"]


@pytest.mark.parametrize("kind", ["flatness", "pure_pursuit", "lqr", "kanayama", "mpc"])
def test_command_many_is_the_same_calls_in_order(optimal, kind):
    """A batch of ticks gives what as many calls of ``command`` give, to the last bit, for
    controllers that keep state between ticks (the flatness tracker integrates its speed, the
    MPC bounds its rates against its previous command)."""
    rng = np.random.default_rng(3)
    ts = np.linspace(0.0, optimal.duration, 300)
    s = optimal.sample(ts)
    states = np.column_stack([s.x, s.y, s.theta, s.v]) + rng.normal(0.0, [0.05, 0.05, 0.05, 0.02], size=(300, 4))
    batch = nh.TRACKERS[kind](optimal).command_many(ts, states)
    one = nh.TRACKERS[kind](optimal)
    calls = np.array([one.command(t, state) for t, state in zip(ts, states, strict=True)])
    assert batch.shape == (300, 2) and np.array_equal(batch, calls)
    # The state read in place from a tuple, a list or a float64 array: one answer.
    tracker = nh.TRACKERS[kind](optimal)
    first = tracker.command(1.0, tuple(states[0]))
    for form in (list(states[0]), states[0]):
        tracker.reset()
        assert tracker.command(1.0, form) == first


@pytest.mark.parametrize(
    ("ts", "states", "message"),
    [
        (np.zeros(3), np.zeros((2, 4)), "states has shape (2, 4), expected (3, 4): one [x, y, theta, v] per time"),
        (np.zeros(2), [[0, 0, 0, 0], [0, math.nan, 0, 0]], "states[1, 1]=NaN must be finite"),
        ([0.0, math.inf], np.zeros((2, 4)), "ts[1]=inf must be finite"),
        (np.zeros((2, 2)), np.zeros((2, 4)), "ts has shape (2, 2), expected 1 dimensions"),
    ],
)
def test_command_many_refuses_bad_arrays_by_name(optimal, ts, states, message):
    with pytest.raises(nh.InvalidInputError) as info:
        nh.KanayamaTracker(optimal).command_many(ts, states)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("t", "state", "message"),
    [
        (True, (0, 0, 0, 0), "t=True must be a number"),
        ("1", (0, 0, 0, 0), "t='1' must be a number"),
        (1.0, "abcd", "state[0]='a' must be a number"),
        (1.0, 5.0, "state=5.0 must be a sequence of numbers"),
        (1.0, np.zeros(3), "state has 3 values, expected 4: [x, y, theta, v]"),
        (1.0, (0, 0, 0, 1e400), "state[3]=inf must be finite"),
    ],
)
def test_a_command_names_what_is_wrong_with_its_arguments(optimal, t, state, message):
    with pytest.raises(nh.InvalidInputError) as info:
        nh.KanayamaTracker(optimal).command(t, state)
    assert str(info.value) == message


@pytest.mark.parametrize("offset", [(0.5, math.pi / 2), (-0.5, -math.pi / 2), (0.5, 2.5)])
def test_the_nonlinear_mpc_tracks_better_from_far_off(offset):
    """0.5 m and 90° (or 143°) off a line and a circle, where the linearization along the
    reference is poor: the real-time-iteration MPC has the lower RMS error, both end on it."""
    robot = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
    for reference in (nh.line((0, 0, 0), length=12.0, speed=0.5), nh.circle((0, 0), radius=1.5, speed=0.5, laps=2)):
        s0 = reference.sample(0.0)
        start = (s0.x[0] - offset[0] * math.sin(s0.theta[0]), s0.y[0] + offset[0] * math.cos(s0.theta[0]),
                 s0.theta[0] + offset[1], 0.0)
        runs = [nh.simulate(nh.MpcTracker(reference, horizon=20, nonlinear=nonlinear, robot=robot),
                            reference=reference, initial=start, period=0.05) for nonlinear in (False, True)]
        linear, rti = (r.metrics for r in runs)
        assert rti.rms_position_error < linear.rms_position_error, (linear, rti)
        assert rti.final_position_error < 0.03 and rti.solver_failures == 0


def test_the_flatness_tracker_inverts_j_in_reverse_and_holds_its_speed_off_zero():
    """ω = w⊥/V for V < 0 too (det J = V ≠ 0); below 0.01 m/s the V in J is ±0.01 with V's
    sign; at V = 0 the reference's direction. Checked against J's inverse written here."""
    reference = nh.line((0.0, 0.0, 0.0), length=5.0, speed=0.5)
    robot = nh.Robot(v_max=1.0, omega_max=100.0, a_max=100.0, omega_dot_max=math.inf)
    tracker = nh.FlatnessTracker(reference, kpx=1.0, kdx=2.0, kpy=1.0, kdy=2.0, robot=robot)
    s = reference.sample(1.0)
    for state in [(0.4, 0.2, 0.3, -0.3), (0.6, -0.1, -0.2, 0.3), (0.5, 0.1, 0.1, -0.004), (0.5, 0.1, 0.1, 0.0)]:
        x, y, theta, v = state
        w1 = s.xdd[0] + (s.x[0] - x) + 2 * (s.xd[0] - v * math.cos(theta))
        w2 = s.ydd[0] + (s.y[0] - y) + 2 * (s.yd[0] - v * math.sin(theta))
        speed = v if abs(v) >= 0.01 else math.copysign(0.01, v) if v != 0 else 0.01
        a, omega = np.linalg.solve([[math.cos(theta), -speed * math.sin(theta)], [math.sin(theta), speed * math.cos(theta)]],
                                   [w1, w2])
        assert tracker.law(1.0, state) == pytest.approx((a, omega), rel=1e-12)


def test_the_flatness_tracker_does_not_lose_a_robot_that_reverses_under_noise():
    """The lecture's time-optimal reference, from 25 cm and 0.4 rad off, under input and
    measurement noise, 40 seeds: with ω = 0 at V < 0 most runs reversed and were lost (RMS of
    metres); now every run stays within 25 cm RMS, as Kanayama's and LQR's do."""
    from nonholo.suite import ROBOT, references

    reference = references()["lecture"]
    s = reference.sample(0.0)
    theta = s.theta[0]
    initial = (s.x[0] - 0.25 * math.sin(theta), s.y[0] + 0.25 * math.cos(theta), theta + 0.4, s.v[0])
    batch = nh.simulate_many([nh.FlatnessTracker(reference, robot=ROBOT) for _ in range(40)], initial=initial,
                             reference=reference, input_noise=(0.1, 0.3), measurement_noise=(0.005, 0.005, 0.01, 0.01),
                             trajectories=False)
    assert batch.rms_position_error.max() < 0.25, np.sort(batch.rms_position_error)[-5:]


def test_a_tracker_says_what_its_last_ticks_optimization_did():
    """MpcTracker.solver after a command: 'Solved' with its iterations on an easy tick; stopped
    by a budget of one iteration from 30 cm off; None before the first command and for a
    tracker without an optimization."""
    reference = nh.line((0.0, 0.0, 0.0), length=3.0, speed=0.5)
    robot = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
    easy, capped = nh.MpcTracker(reference, robot=robot), nh.MpcTracker(reference, robot=robot, max_iterations=1)
    assert easy.solver is None
    easy.command(0.0, (0.0, 0.0, 0.0, 0.5))
    assert easy.solver.solved and easy.solver.status == "Solved" and 1 <= easy.solver.iterations <= 100
    capped.command(0.0, (0.0, 0.3, 0.5, 0.0))
    assert not capped.solver.solved and capped.solver.iterations == 1 and capped.solver.status == "MaxIterations"
    kanayama = nh.KanayamaTracker(reference, robot=robot)
    kanayama.command(0.0, (0.0, 0.0, 0.0, 0.5))
    assert kanayama.solver is None


def test_pure_pursuit_goes_by_the_family_name_and_keeps_the_old_one():
    reference = nh.line((0.0, 0.0, 0.0), length=3.0, speed=0.5)
    assert nh.PurePursuit is nh.PurePursuitTracker and nh.TRACKERS["pure_pursuit"] is nh.PurePursuitTracker
    assert isinstance(nh.PurePursuit(reference), nh.Controller)


def test_a_tracker_registered_in_the_core_alone_runs_in_simulate_a_scenario_a_sweep_and_the_tuner(tmp_path):
    """Regulated pure pursuit is its law's file and one entry in the core's TRACKERS: the
    Python class, the scenario reader, the sweep and the tuner take it from there."""
    import dataclasses

    from nonholo.nav import navigate
    from nonholo.runner import run_sweep
    from nonholo.scenario import default_scenario
    from nonholo.sweep import parse_sweep
    from nonholo.tune import parse_tuning, tune

    kind = "regulated_pure_pursuit"
    assert kind in nh._core.TRACKERS and nh.TRACKERS[kind] is nh.RegulatedPurePursuitTracker
    reference = nh.line((0.0, 0.0, 0.0), length=2.0, speed=0.5)
    assert nh.simulate(nh.TRACKERS[kind](reference), reference=reference).metrics.max_position_error < 1e-9
    assert navigate(dataclasses.replace(default_scenario(), controller=kind, gains={})).status == "done"
    case = ('[case]\nreference = "lecture"\npark_time = 10.0\ntolerance = [0.05, 0.1]\n'
            f'[case.controller]\nkind = "{kind}"\n')
    sweep = run_sweep(parse_sweep("runs = 2\n" + case + '[vary]\n"controller.kv" = [1.0, 3.0]\n', source="s"),
                      tmp_path, progress=False)
    assert len(sweep.summary) == 2 and all(row["success_rate"] == 1.0 for row in sweep.summary)
    tuning = case + ('[tune]\ngains = ["controller"]\noffsets = [[0.0, 0.0, 0.0]]\ntrain_seeds = 1\ntest_seeds = 1\n'
                     'trials = 2\n')
    result = tune(parse_tuning(tuning, source="t"), progress=False)
    assert set(result.toml().split("[controller]")[1].split("\n[")[0].split()) >= {"kind", "=", f'"{kind}"'}
