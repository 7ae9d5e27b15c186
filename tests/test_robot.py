"""One robot through every layer: the timing law, the trackers, the parking and the plant all
see the same `nh.Robot`, and the closed loop holds where they meet."""

import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.cli import PARK_TOLERANCE, track_and_park

ROBOT = nh.Robot()  # 0.5 m/s, 1 rad/s, 0.5 m/s², 2 rad/s²: the demo's and the scenarios' robot
FREE = nh.Robot(v_max=math.inf, omega_max=math.inf, a_max=math.inf, omega_dot_max=math.inf)
NOISE = (0.02, 0.05)


def lecture_plan():
    return nh.plan_flat(nh.LECTURE_START, nh.LECTURE_GOAL, nh.LECTURE_TF)


def within(values, bound, slack=1e-9):
    return bool(np.all(np.abs(values) <= bound * (1 + slack) + 1e-12))


@pytest.mark.parametrize("seed", range(20))
def test_the_rest_to_rest_demo_parks_for_every_seed(seed):
    # `nonholo demo --start 0 0 0 0 --goal 5 0 0 0 --seed SEED`: the same plan, law and loop.
    goal = (5.0, 0.0, 0.0)
    reference = nh.plan_flat((0, 0, 0, 0), (*goal, 0), nh.LECTURE_TF).time_optimal(ROBOT, v_start=0.0, v_end=0.0)
    run = track_and_park(reference.trajectory, goal, ROBOT, period=0.02, omega_n=1.5, input_noise=NOISE, seed=seed,
                         park_time=30.0)
    assert run.stopped_at_goal, (seed, run.metrics)
    assert run.metrics.final_position_error <= PARK_TOLERANCE[0] and run.metrics.final_heading_error <= PARK_TOLERANCE[1]
    assert within(run.limited[:, 0], ROBOT.v_max) and within(run.limited[:, 1], ROBOT.omega_max)
    assert within(run.commands[:, 1], ROBOT.omega_max), "the controller itself commands no ω beyond the robot's"
    assert run.modes[0] == "track" and run.modes[-1] in ("park", "align")


def test_the_demo_reports_parked(tmp_path):
    from nonholo.cli import main

    assert main(["demo", "--start", "0", "0", "0", "0", "--goal", "5", "0", "0", "0", "--out", str(tmp_path)]) == 0


def rms(reference, robot, noise=(0.0, 0.0), seed=1):
    run = nh.simulate(nh.LqrTracker(reference, robot=robot), reference=reference, input_noise=noise, seed=seed)
    return run.metrics.rms_position_error, run


@pytest.mark.parametrize(("robot", "ratio"), [(FREE.replace(a_max=0.5), 1.2), (ROBOT, 5.0)],
                         ids=["a_max only", "every bound"])
def test_lqr_on_the_rescaled_lecture_reference_with_bounds_and_input_noise(robot, ratio):
    # The limits act on the command, the noise disturbs the motion: neither is mistaken for
    # the other. Over noise seeds 0-9: a_max alone leaves the noisy RMS error as it is on an
    # unbounded robot; with every bound (the reference runs at the robot's v_max, so the speed
    # the noise takes is not made up until the reference slows) it is 1.7-5.1 times it, median 2.6.
    rescaled = lecture_plan().rescaled(v_max=0.5, omega_max=1.0)
    ratios = [rms(rescaled, robot, NOISE, seed)[0] / rms(rescaled, FREE, NOISE, seed)[0] for seed in range(10)]
    assert np.median(ratios) <= ratio, ratios
    _, run = rms(rescaled, robot, NOISE)
    assert rms(rescaled, robot)[0] <= 2.5 * rms(rescaled, FREE)[0]
    assert run.metrics.saturated_fraction < 0.05
    assert within(np.diff(run.limited[:, 0]), robot.a_max * 0.02)


def test_lqr_on_the_time_optimal_reference_at_the_acceleration_bound_with_input_noise():
    # The law runs at a_max = 0.5 m/s² where it accelerates: within 2× the noise-only error.
    a_only = FREE.replace(a_max=0.5)
    optimal = lecture_plan().time_optimal(ROBOT).trajectory
    bounded, run = rms(optimal, a_only, NOISE)
    assert bounded <= 2 * rms(optimal, FREE, NOISE)[0]
    assert np.max(np.abs(run.applied[:, 0] - run.commands[:, 0])) < 0.15, "the applied speed is the command's"


def test_the_flatness_tracker_on_a_limited_robot_ends_at_the_plan_end():
    # The lecture's plan peaks at 0.9 m/s; the robot does 0.5 m/s: the tracker falls behind
    # and catches up at the end instead of winding up.
    plan = lecture_plan()
    run = nh.simulate(nh.FlatnessTracker(plan), reference=plan, duration=plan.duration + 20.0)
    assert run.metrics.final_position_error < 0.02, run.metrics
    assert within(run.commands[:, 0], ROBOT.v_max) and within(run.commands[:, 1], ROBOT.omega_max)


def trackers(reference, robot):
    return [cls(reference, robot=robot) for cls in nh.TRACKERS.values()]


def test_no_tracker_turns_faster_than_omega_max_at_rest():
    # At rest 0.3 m to the side of the reference's start, where det J = V = 0 for flatness.
    reference = nh.line((0.0, 0.0, 0.0), length=5.0, speed=0.5)
    for tracker in [*trackers(reference, ROBOT), nh.FlatnessTracker.from_damping(reference, zeta=1.0, omega_n=1.5)]:
        for side in (0.3, -0.3):
            v, omega = tracker.command(0.0, (0.0, side, 0.0, 0.0))
            assert abs(omega) <= ROBOT.omega_max * (1 + 1e-12), (type(tracker).__name__, omega)
            assert abs(v) <= ROBOT.v_max * (1 + 1e-12)
            tracker.reset()
        run = nh.simulate(tracker, reference=reference, initial=(0.0, 0.3, 0.0, 0.0), duration=3.0)
        assert within(run.commands[:, 1], ROBOT.omega_max), type(tracker).__name__


def test_mpc_commands_within_the_robots_bounds_at_the_control_period():
    # Its prediction step (0.05 s) is not the control period (0.02 s): its rate bounds hold per tick.
    plan = lecture_plan().rescaled(v_max=0.5, omega_max=1.0)
    run = nh.simulate(nh.MpcTracker(plan, robot=ROBOT), reference=plan, period=0.02)
    assert within(run.commands[:, 0], ROBOT.v_max) and within(run.commands[:, 1], ROBOT.omega_max)
    assert within(np.diff(run.commands[:, 0]), ROBOT.a_max * 0.02)
    assert within(np.diff(run.commands[:, 1]), ROBOT.omega_dot_max * 0.02)
    # The plant starts turning at ω = 0, the reference at 0.27 rad/s: only the first ticks are clipped.
    assert not run.saturated[run.t > 0.5].any(), "the plant had nothing to change"
    assert run.metrics.max_position_error < 0.03


def random_robot(rng):
    drive = None
    if rng.random() < 0.5:
        drive = nh.DiffDrive(wheel_radius=0.05, track_width=float(rng.uniform(0.2, 0.5)),
                             wheel_speed_max=float(rng.uniform(8.0, 30.0)))
    return nh.Robot(v_max=float(rng.uniform(0.3, 1.5)), omega_max=float(rng.uniform(0.5, 3.0)),
                    a_max=float(rng.uniform(0.3, 2.0)), omega_dot_max=float(rng.uniform(1.0, 6.0)), drive=drive)


def sample_cases():
    """The 40 seeded cases: each a tracker (in turn), a random robot, a quintic plan between random
    poses timed at 0.8 of the robot's limits, input noise, a seed and an actuation delay."""
    rng = np.random.default_rng(20261213)
    for case in range(40):
        robot = random_robot(rng)
        start = (*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi), 0.0)
        goal = (*rng.uniform(2, 4, 2), rng.uniform(-math.pi, math.pi), 0.0)
        plan = nh.plan_flat(start, goal, 10.0, basis="quintic")
        timing = nh.Robot(v_max=0.8 * robot.v_max, omega_max=0.8 * robot.omega_max, a_max=0.8 * robot.a_max,
                          omega_dot_max=0.8 * robot.omega_dot_max, drive=robot.drive)
        reference = plan.time_optimal(timing, v_start=0.0, v_end=0.0).trajectory
        name = list(nh.TRACKERS)[case % len(nh.TRACKERS)]
        noise = tuple(rng.uniform(0, 0.03, 2))
        yield case, name, robot, reference, noise, int(rng.integers(1 << 32)), int(rng.integers(0, 3))


def run_case(name, robot, reference, noise, seed, delay):
    return nh.simulate(nh.TRACKERS[name](reference, robot=robot), reference=reference, period=0.02,
                       input_noise=noise, seed=seed, delay=delay)


# The sample's cases that lose their tracker (the strict expected failures below): the MPC on
# a diff drive with an ω̇ bound of 1.2 rad/s² and a delay of 1 ends 6 m off (its command freezes
# on the wheel limit); regulated pure pursuit falls 0.4–1 m behind a reference that starts with
# a tight turn and cannot catch up.
LOST = {11: "mpc", 26: "regulated_pure_pursuit", 32: "regulated_pure_pursuit"}


def test_random_robots_references_and_seeds_keep_every_limit_and_the_exact_step():
    period = 0.02
    errors: dict[str, list[float]] = {}
    for case, name, robot, reference, noise, seed, delay in sample_cases():
        run = run_case(name, robot, reference, noise, seed, delay)
        label = (case, name, robot)
        v, omega = run.limited[:, 0], run.limited[:, 1]
        assert within(v, robot.v_max) and within(omega, robot.omega_max), label
        assert within(np.diff(v), robot.a_max * period) and within(np.diff(omega), robot.omega_dot_max * period), label
        if robot.drive is not None:
            wheels = np.array([robot.drive.wheel_speeds(a, b) for a, b in run.limited])
            assert within(wheels, robot.drive.wheel_speed_max), label
        # The motion: the exact step of the limited command plus the noise, and nothing else.
        for k in range(0, len(run.t) - 1, 7):
            step = nh.unicycle_step(run.states[k, :3], run.applied[k], run.t[k + 1] - run.t[k])
            assert step == pytest.approx(run.states[k + 1, :3], abs=1e-12), label
            assert run.states[k + 1, 3] == run.applied[k, 0]
        disturbance = run.applied - run.limited
        assert np.std(disturbance, axis=0) == pytest.approx(noise, rel=0.2, abs=1e-12), label
        if case in LOST:
            assert name == LOST[case], label
        else:
            errors.setdefault(name, []).append(run.metrics.max_position_error)
    worst = {name: max(e) for name, e in errors.items()}
    # Pure pursuit steers at a point 0.1 m ahead and chatters against the ω̇ bound on some of
    # these robots (up to 99 % of ticks clipped) and falls metres behind, how far depending on
    # the rounding of a chattering command: a known defect, held here only to not run away.
    assert worst.pop("pure_pursuit") < 5.0
    assert max(worst.values()) < 0.25, worst


@pytest.mark.parametrize("lost", sorted(LOST))
@pytest.mark.xfail(strict=True, reason="lost on a robot of the random sample (LOST)")
def test_a_tracker_keeps_within_a_quarter_metre_on_a_hard_robot_of_the_sample(lost):
    case, name, *setting = next(c for c in sample_cases() if c[0] == lost)
    assert run_case(name, *setting).metrics.max_position_error < 0.25


def test_the_navigator_commands_within_its_robot():
    from nonholo.nav import navigate
    from nonholo.scenario import default_scenario

    result = navigate(default_scenario())
    robot, period = result.scenario.robot, result.scenario.period
    assert result.status == "done"
    assert within(result.limited[:, 0], robot.v_max) and within(result.limited[:, 1], robot.omega_max)
    assert within(np.diff(result.limited[:, 0]), robot.a_max * period)
    assert within(np.diff(result.limited[:, 1]), robot.omega_dot_max * period)


def test_the_law_is_a_pure_function_and_the_command_its_saturation():
    # Kanayama et al. (1990), written here: V = V_d cos e_θ + kx e_x, ω = ω_d + V_d (ky e_y + kθ sin e_θ).
    reference = nh.circle((0.0, 0.0), radius=1.0, speed=0.8, laps=1.0)
    tracker = nh.KanayamaTracker(reference, kx=1.0, ky=4.0, ktheta=2.0)
    rng = np.random.default_rng(5)
    for _ in range(100):
        t, state = rng.uniform(0, 7), (*rng.uniform(-1.5, 1.5, 2), rng.uniform(-3, 3), 0.5)
        r = reference.sample(t)
        c, s = math.cos(state[2]), math.sin(state[2])
        dx, dy = r.x[0] - state[0], r.y[0] - state[1]
        ex, ey, et = c * dx + s * dy, -s * dx + c * dy, nh.wrap_angle(r.theta[0] - state[2])
        expected = (r.v[0] * math.cos(et) + ex, r.omega[0] + r.v[0] * (4.0 * ey + 2.0 * math.sin(et)))
        law = tracker.law(t, state)
        assert law == pytest.approx(expected, abs=1e-12)
        assert tracker.law(t, state) == law, "pure: the same answer twice"
        assert tracker.command(t, state) == pytest.approx(ROBOT.saturate(*law), abs=1e-15)
    assert nh.MpcTracker(reference).law(0.0, (0, 0, 0, 0)) is None


def test_the_cores_errors_carry_the_field_as_data():
    with pytest.raises(nh.InvalidInputError) as info:
        nh.Robot(omega_dot_max=-1.0)
    error = info.value
    assert (error.field, error.value, error.allowed) == ("omega_dot_max", "-1.0", "> 0 [rad/s^2] (inf for no bound)")
    assert str(error) == "omega_dot_max=-1.0 must be > 0 [rad/s^2] (inf for no bound)"
    with pytest.raises(nh.InvalidInputError) as info:
        nh.LqrTracker(nh.line((0, 0, 0), length=1.0, speed=0.5), q=(1.0, math.nan, 1.0))
    assert info.value.field == "q[1]"
