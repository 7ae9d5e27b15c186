"""Property-based fuzzing of the public API (issue 16): every call on hostile numbers (NaN, ±inf,
±0, subnormals, 1e±300, huge integers) and on mutated files ends in a finite result or a typed
error (InvalidInputError, InfeasibleError), never another exception, a NaN or a hang.

The budget is fixed and seeded (``derandomize``) for CI; a longer run:
``NONHOLO_FUZZ_EXAMPLES=20000 pytest tests/test_fuzz.py``.
"""

import math
import os

import nonholo as nh
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nonholo.maps import load_map
from nonholo.scenario import parse_scenario

EXAMPLES = int(os.environ.get("NONHOLO_FUZZ_EXAMPLES", "150"))
FUZZ = settings(max_examples=EXAMPLES, derandomize=True, deadline=30_000,  # ms: no example may hang
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
TYPED = (nh.InvalidInputError, nh.InfeasibleError)

SPECIAL = [0.0, -0.0, 5e-324, 1e-300, 1e-100, 1e-12, 0.5, 1.0, 3.0, 1e12, 1e100, 1e300, -1e300, -1.0, math.inf,
           -math.inf, math.nan]
wild = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                 st.floats(min_value=-10, max_value=10))
sane = st.floats(min_value=-10, max_value=10, allow_nan=False)
positive = st.one_of(st.sampled_from([1e-300, 1e-100, 1e-6, 0.1, 1.0, 50.0, 1e100, 1e300, math.inf]),
                     st.floats(min_value=1e-3, max_value=100))


def finite(values) -> bool:
    return bool(np.all(np.isfinite(np.asarray(values, dtype=float))))


def typed_or(call):
    """The call's result, or None when it refused with a typed error."""
    try:
        return call()
    except TYPED:
        return None


def sampled(trajectory) -> bool:
    """Finite samples, but for the curvature where the path is at rest: there it may be ±inf
    (κ ~ s^(-1/2) out of a rest start), never NaN."""
    s = trajectory.sample(np.linspace(0.0, trajectory.duration, 50))
    table = s.as_array()
    moving = s.v != 0
    curvature_ok = finite(table[moving][:, [8, 9]]) and not np.isnan(table[:, [8, 9]]).any()
    return (finite(np.delete(table, [8, 9], axis=1)) and curvature_ok and trajectory.duration > 0
            and math.isfinite(trajectory.duration))


def geometry_ok(path) -> bool:
    g = path.geometry(np.linspace(0.0, path.length, 20))
    return all(finite(getattr(g, f)) for f in ("s", "x", "y", "theta", "kappa", "dkappa_ds")) and path.length > 0


FUZZ_ROBOT = nh.Robot(v_max=1.0, omega_max=0.6, a_max=0.5, omega_dot_max=0.3)


def timed_ok(path) -> bool:
    """The path's time-optimal law rest to rest is refused by type, or finite, and certified or
    saying why not."""
    law = typed_or(lambda: path.time_optimal(FUZZ_ROBOT, grid=50, rounds=1))
    return law is None or ((law.certified or isinstance(law.caveat, str)) and sampled(law.trajectory))


@FUZZ
@given(st.lists(st.tuples(wild, wild), min_size=0, max_size=5), st.one_of(st.none(), st.tuples(
    st.one_of(st.none(), wild), st.one_of(st.none(), wild))))
def test_waypoint_paths_are_finite_or_refused(points, headings):
    path = typed_or(lambda: nh.waypoint_path(points, headings=headings))
    assert path is None or (geometry_ok(path) and timed_ok(path))


@FUZZ
@given(st.lists(st.tuples(wild, wild), min_size=0, max_size=6), st.lists(wild, min_size=3, max_size=3))
def test_curvature_paths_are_finite_or_refused(table, start):
    s, kappa = [p[0] for p in table], [p[1] for p in table]
    path = typed_or(lambda: nh.curvature_path(s, kappa, start=start))
    assert path is None or (geometry_ok(path) and timed_ok(path))


@FUZZ
@given(wild, wild, wild, wild, st.lists(wild, min_size=3, max_size=3))
def test_composed_primitives_are_finite_or_refused(length, radius, angle, kappa, start):
    path = typed_or(lambda: nh.line_path(length, start=start) + nh.arc_path(radius, angle)
                    + nh.clothoid_path(length, kappa, 0.0))
    assert path is None or (geometry_ok(path) and timed_ok(path))


@FUZZ
@given(st.lists(wild, min_size=4, max_size=4), st.lists(wild, min_size=4, max_size=4), wild)
def test_flat_plans_are_finite_or_refused(start, goal, tf):
    plan = typed_or(lambda: nh.plan_flat(start, goal, tf))
    assert plan is None or sampled(plan)


@FUZZ
@given(st.lists(wild, min_size=3, max_size=3), wild, wild, st.integers(min_value=-3, max_value=3))
def test_primitives_are_finite_or_refused(pose, a, b, laps):
    for build in (lambda: nh.line(pose, length=a, speed=b), lambda: nh.circle(pose[:2], radius=a, speed=b, laps=laps),
                  lambda: nh.figure_eight(pose[:2], size=a, period=b, laps=laps)):
        trajectory = typed_or(build)
        assert trajectory is None or sampled(trajectory)


@FUZZ
@given(st.lists(positive, min_size=4, max_size=4), st.one_of(st.none(), st.lists(positive, min_size=3, max_size=3)),
       wild, wild)
def test_a_robot_saturates_any_finite_command_into_its_bounds(bounds, drive, v, omega):
    robot = typed_or(lambda: nh.Robot(v_max=bounds[0], omega_max=bounds[1], a_max=bounds[2], omega_dot_max=bounds[3],
                                      drive=None if drive is None else nh.DiffDrive(
                                          wheel_radius=drive[0], track_width=drive[1], wheel_speed_max=drive[2])))
    if robot is None or not (math.isfinite(v) and math.isfinite(omega)):
        return
    sv, somega = robot.saturate(v, omega)
    assert finite((sv, somega)) and abs(sv) <= robot.v_max * (1 + 1e-12) and abs(somega) <= robot.omega_max * (1 + 1e-12)
    if v or omega:
        assert (sv, somega) != (0.0, 0.0) or robot.drive is not None


REFERENCE = nh.circle((0.0, 0.0), radius=1.0, speed=0.5, laps=1.0)


@FUZZ
@given(st.sampled_from(sorted(nh.TRACKERS)), st.lists(positive, min_size=3, max_size=3),
       st.lists(sane, min_size=4, max_size=4), st.floats(min_value=-5, max_value=30))
def test_trackers_give_finite_commands_within_the_robot(kind, gains, state, t):
    settings_of = {
        "flatness": dict(kpx=gains[0], kdx=gains[1], kpy=gains[2], kdy=gains[0]),
        "pure_pursuit": dict(lookahead=gains[0], lookahead_time=gains[1], kv=gains[2]),
        "regulated_pure_pursuit": dict(lookahead_time=gains[0], min_lookahead=gains[1], max_lookahead=gains[2],
                                       min_radius=gains[0], kv=gains[1]),
        "lqr": dict(q=gains, r=gains[:2]),
        "kanayama": dict(kx=gains[0], ky=gains[1], ktheta=gains[2]),
        "mpc": dict(q=gains, r=gains[:2], horizon=3),
    }
    tracker = typed_or(lambda: nh.TRACKERS[kind](REFERENCE, **settings_of[kind]))
    if tracker is None:
        return
    v, omega = tracker.command(t, state)
    robot = tracker.robot
    assert finite((v, omega)) and abs(v) <= robot.v_max * (1 + 1e-9) and abs(omega) <= robot.omega_max * (1 + 1e-9)


@FUZZ
@given(st.lists(wild, min_size=3, max_size=3), st.lists(positive, min_size=3, max_size=3),
       st.lists(sane, min_size=4, max_size=4))
def test_the_posture_regulator_is_finite_or_refused(goal, gains, state):
    park = typed_or(lambda: nh.PostureRegulator(goal, k1=gains[0], k2=gains[1], k3=gains[2]))
    if park is not None:
        assert finite(park.command(0.0, state)) and finite(park.lyapunov([state]))


PLAN = nh.plan_flat(nh.LECTURE_START, nh.LECTURE_GOAL, nh.LECTURE_TF)


@FUZZ
@given(st.lists(positive, min_size=4, max_size=4), wild, wild)
def test_time_optimal_laws_are_finite_or_refused(bounds, v_start, v_end):
    robot = typed_or(lambda: nh.Robot(v_max=bounds[0], omega_max=bounds[1], a_max=bounds[2], omega_dot_max=bounds[3]))
    if robot is None:
        return
    result = typed_or(lambda: PLAN.time_optimal(robot, v_start=v_start, v_end=v_end, grid=100))
    assert result is None or sampled(result.trajectory)


@FUZZ
@given(st.lists(wild, min_size=2, max_size=2), st.lists(wild, min_size=4, max_size=4), wild,
       st.integers(min_value=-2, max_value=5), st.integers(min_value=-1, max_value=2**70))
def test_short_simulations_are_finite_or_refused(input_noise, measurement_noise, period, delay, seed):
    run = typed_or(lambda: nh.simulate(nh.KanayamaTracker(REFERENCE), reference=REFERENCE, duration=0.5,
                                       period=period, input_noise=input_noise, measurement_noise=measurement_noise,
                                       delay=delay, seed=seed))
    assert run is None or (finite(run.states) and finite(run.commands))


@FUZZ
@given(st.lists(wild, min_size=2, max_size=2), st.lists(wild, min_size=4, max_size=4), wild, wild,
       st.integers(min_value=-2, max_value=5),
       st.lists(st.one_of(st.integers(min_value=-2, max_value=2**70), st.floats(), st.text(max_size=2)), min_size=2,
                max_size=2), st.booleans())
def test_batches_are_finite_or_refused_as_simulate_is(input_noise, measurement_noise, period, duration, delay, seeds,
                                                      trajectories):
    """The batch surface (lanes for Kanayama and flatness, chunks for LQR): a typed error or
    finite results, never a panic or a bare exception; what simulate refuses, it refuses."""
    settings = dict(reference=REFERENCE, period=period, duration=duration if abs(duration) < 2 else 2.0,
                    input_noise=input_noise, measurement_noise=measurement_noise, delay=delay)
    alone = typed_or(lambda: nh.simulate(nh.KanayamaTracker(REFERENCE), **settings))
    trackers = [nh.KanayamaTracker(REFERENCE), nh.FlatnessTracker(REFERENCE), nh.LqrTracker(REFERENCE)]
    batch = typed_or(lambda: nh.simulate_many(trackers[:len(seeds)], seeds=seeds, trajectories=trajectories, **settings))
    if alone is None:
        assert batch is None
    if batch is not None:
        assert finite(batch.states if trajectories else batch.max_position_error)


FILE_SURFACES = {
    "sweep": ('runs = 2\nfirst_seed = 0\n[case]\nreference = "straight"\npark_time = 1.0\noffset = [0.1, 0.0, 0.1]\n'
              '[case.noise]\ninput = [0.02, 0.05]\n[vary]\n"controller.kind" = ["kanayama", "lqr"]\n'),
    "tune": ('[case]\nreference = "straight"\npark_time = 1.0\n[case.controller]\nkind = "kanayama"\n[tune]\n'
             'gains = ["controller"]\noffsets = [[0.0, 0.0, 0.0]]\ntrain_seeds = 1\ntest_seeds = 1\ntrials = 2\n'
             'seed = 0\n[tune.cost]\nrms_tracking_error = 1.0\nfailure = 1.0\n'),
}


@settings(max_examples=min(EXAMPLES, 40), derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.sampled_from(sorted(FILE_SURFACES)), st.data())
def test_mutated_sweep_and_tuning_files_run_or_exit_2_with_one_line(tmp_path, kind, data):
    """The CLI on a mutated sweep or tuning file: exit 0, or exit 2 with one line naming the
    file; never a traceback."""
    import contextlib
    import io

    from nonholo.cli import main

    text = list(FILE_SURFACES[kind])
    for _ in range(data.draw(st.integers(min_value=1, max_value=4))):
        at = data.draw(st.integers(min_value=0, max_value=len(text) - 1))
        text[at] = data.draw(st.sampled_from(list('[]{}="#.,-0123456789e\n xinfa')))
    path = tmp_path / f"f.{kind}.toml"
    path.write_text("".join(text))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main([kind, str(path), "--out", str(tmp_path / "out"), "--quiet"])
    message = err.getvalue().strip()
    assert code == 0 or (code == 2 and message.startswith(f"nonholo {kind}: ") and "\n" not in message), message


@settings(max_examples=min(EXAMPLES, 30), derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.sampled_from([1e-3, 0.02, 0.5, 7.0, 1e6, 3e9, 1e10]), st.sampled_from(["", ".", "bag", "link", "file"]))
def test_bags_are_written_or_refused_by_name(tmp_path, period, where):
    """write_bag on runs of any period (stamps past int32 refused) and into any path: a bag, or
    a typed error, and nothing the caller had is touched."""
    pytest.importorskip("rosbags")
    from nonholo.bag import write_bag

    (tmp_path / "keep.txt").write_text("keep")
    (tmp_path / "file").write_text("keep")
    if not (tmp_path / "link").exists():
        (tmp_path / "link").symlink_to(tmp_path / "keep.txt")
    run = nh.simulate(nh.PostureRegulator((1.0, 0.0, 0.0)), initial=(0, 0, 0, 0), period=period, duration=3 * period)
    target = tmp_path / where if where not in ("", ".") else where
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        bag = typed_or(lambda: write_bag(run, target, overwrite=True))
    finally:
        os.chdir(cwd)
    assert (tmp_path / "keep.txt").read_text() == "keep" and (tmp_path / "file").read_text() == "keep"
    assert bag is None or bag.suffix == ".mcap"


OFFICE = (nh.scenario.resources.files("nonholo") / "scenarios" / "office.toml").read_text()


@FUZZ
@given(st.data())
def test_mutated_scenarios_parse_or_are_refused(tmp_path, data):
    text = list(OFFICE)
    for _ in range(data.draw(st.integers(min_value=1, max_value=6))):
        at = data.draw(st.integers(min_value=0, max_value=len(text) - 1))
        text[at] = data.draw(st.sampled_from(list('[]{}="#.,-0123456789e\n xinfa')))
    scenario = typed_or(lambda: parse_scenario("".join(text), source="s.toml", folder=tmp_path))
    if scenario is not None:
        typed_or(lambda: nh.scenario.tracker_spec(scenario))


MAP_YAML = "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


@FUZZ
@given(st.data())
def test_mutated_map_files_load_or_are_refused(tmp_path, data):
    text = bytearray(MAP_YAML.encode())
    for _ in range(data.draw(st.integers(min_value=1, max_value=5))):
        at = data.draw(st.integers(min_value=0, max_value=len(text) - 1))
        text[at] = data.draw(st.sampled_from(list(b"[]{}:&*!|>-0123456789e\n x\xff")))
    image = bytearray(b"P5\n4 4\n255\n" + bytes(range(0, 256, 16)))
    if data.draw(st.booleans()):
        at = data.draw(st.integers(min_value=0, max_value=len(image) - 1))
        image[at] = data.draw(st.integers(min_value=0, max_value=255))
    (tmp_path / "m.pgm").write_bytes(bytes(image))
    (tmp_path / "m.yaml").write_bytes(bytes(text))
    loaded = typed_or(lambda: load_map(tmp_path / "m.yaml"))
    assert loaded is None or loaded.cells().shape[0] > 0


@pytest.mark.parametrize("kind", sorted(nh.TRACKERS))
def test_a_long_noisy_run_stays_finite(kind):
    """A soak test: 10⁶ periods (MPC: 2·10⁴) with noise on every input and measurement, twice:
    states, commands and metrics stay finite and the memory peak does not grow
    (NONHOLO_SOAK_STEPS sets the length)."""
    steps = int(os.environ.get("NONHOLO_SOAK_STEPS", "1000000"))
    period = 0.005 if kind != "mpc" else 0.05
    steps = steps if kind != "mpc" else steps // 50
    reference = nh.circle((0.0, 0.0), radius=1.0, speed=0.4, laps=math.ceil(0.4 * steps * period / (2 * math.pi)) + 1)
    import resource

    def soak():
        return nh.simulate(nh.TRACKERS[kind](reference), reference=reference, period=period, duration=steps * period,
                           input_noise=(0.05, 0.1), measurement_noise=(0.01, 0.01, 0.02, 0.02), seed=3)

    run = soak()
    # Memory stays flat: a second run of the same length raises the peak by little (no leak).
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    del run
    run = soak()
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss <= 1.1 * peak + 20_000  # [kB]
    metrics = {k: v for k, v in vars(run.metrics).items() if k != "time_to_goal"}  # NaN: never at the goal
    assert finite(run.states) and finite(run.commands) and finite(list(metrics.values()))
    assert run.metrics.max_position_error < 0.5


@settings(max_examples=min(EXAMPLES, 8), derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["--v-max", "--omega-max", "--a-max", "--tf", "--period", "--omega-n", "--dt", "--park-time"]),
       st.sampled_from(["nan", "inf", "-1", "0", "1e300", "1e-300", "abc", "0.3"]))
def test_the_demo_exits_0_or_2_on_hostile_options(tmp_path, option, value):
    import contextlib
    import io

    from nonholo.cli import main

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            code = main(["demo", option, value, "--out", str(tmp_path)])
        except SystemExit as exit:  # argparse refusing a value that is not a number
            code = exit.code
    assert code in (0, 2)
