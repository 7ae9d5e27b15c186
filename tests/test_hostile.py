"""Hostile input (issue 16): what once crashed, hung or returned NaN now gives a result or a
typed error naming the parameter."""

import math

import nonholo as nh
import numpy as np
import pytest
from conftest import ROOT
from nonholo.nav import navigate
from nonholo.scenario import parse_scenario


def test_lqr_weights_give_the_same_gains_at_any_common_scale():
    # Only the ratios of Q and R matter: scaled by 1e90 or 1e-90 the command is the same.
    reference = nh.circle((0.0, 0.0), radius=1.0, speed=0.5, laps=1.0)
    state = (0.1, -1.05, 0.2, 0.4)
    base = nh.LqrTracker(reference, q=(10.0, 10.0, 1.0), r=(1.0, 1.0)).law(2.0, state)
    for scale in (1e90, 1e-90):
        law = nh.LqrTracker(reference, q=(10 * scale, 10 * scale, scale), r=(scale, scale)).law(2.0, state)
        assert law == pytest.approx(base, rel=1e-12)


def test_huge_lqr_weights_are_refused_by_name_instead_of_panicking(tmp_path):
    # They once gave NaN commands, and a navigator panic ("min > max, or either was NaN").
    reference = nh.circle((0.0, 0.0), radius=1.0, speed=0.5, laps=1.0)
    with pytest.raises(nh.InvalidInputError, match=r"^q\[0\]=1e200 must be <= 1e100$"):
        nh.LqrTracker(reference, q=(1e200,) * 3)
    text = ('map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\nmax_time = 30.0\n'
            '[controller]\nkind = "lqr"\nq = [1e300, 1e300, 1e300]\n')
    with pytest.raises(nh.InvalidInputError, match=r"^s.toml: controller.q\[0\]=1e300 must be <= 1e100$"):
        navigate(parse_scenario(text, source="s.toml", folder=tmp_path))


class ThreeValues:
    def command(self, t, state):
        return 1.0, 2.0, 3.0

    def reset(self):
        pass


LINE = nh.line((0.0, 0.0, 0.0), length=2.0, speed=0.5)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: nh.plan_flat(("a", 0, 0, 0.5), (5, 5, 0, 0.5), 10.0), "start[0]='a' must be a number"),
        (lambda: nh.plan_flat((0, 0, 0, 0.5), (5, 5, 0, 0.5), "10"), "tf='10' must be a number"),
        (lambda: nh.line([], length=1.0, speed=1.0), "start=[] must be 3 numbers (x, y, theta)"),
        (lambda: nh.circle(np.int64(3), radius=1.0, speed=1.0), "center=np.int64(3) must be 2 numbers (x, y)"),
        (lambda: nh.simulate(nh.KanayamaTracker(LINE)), "initial=None must be a state (x, y, theta, v) when there is "
                                                        "no reference"),
        (lambda: nh.simulate(ThreeValues(), initial=(0, 0, 0, 0), duration=1.0),
         "command(t, state) of the Python controller returned (1.0, 2.0, 3.0); it must return two numbers (v, omega)"),
        (lambda: nh.PostureRegulator("1.0"), "goal='1.0' must be a sequence of numbers"),
        (lambda: LINE.sample("abc"), "t='abc' must be a number or a 1-D array of times [s]"),
        (lambda: nh.KanayamaTracker(LINE).command(0.0, (0, 0, None, 0)), "state[2]=None must be a number"),
        (lambda: nh.simulate(nh.KanayamaTracker(LINE), reference=LINE, input_noise=(0.1, "x")),
         "input_noise[1]='x' must be a number"),
    ],
)
def test_bad_python_arguments_name_the_parameter(call, message):
    with pytest.raises(nh.InvalidInputError) as info:
        call()
    assert str(info.value) == message


@pytest.mark.parametrize("heading", [0.0, 1.2])
def test_a_robot_that_starts_at_its_goal_parks_where_it_stands(heading, tmp_path):
    text = (f'map = "office"\nstart = [1.0, 1.0, {heading}]\ngoal = [1.01, 1.0, 0.0]\nmax_time = 30.0\n')
    result = navigate(parse_scenario(text, source="s.toml", folder=tmp_path))
    assert result.status == "done", result.failure
    assert result.plans == () and result.metrics()["replans"] == 0
    assert result.summary["final_position_error"] <= 0.05 and result.summary["final_heading_error"] <= 0.05
    from nonholo.plot import plot_navigation

    plot_navigation(result)  # a run without a plan draws too


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: nh.Robot(v_max=1e300), "v_max=1e300 must be <= 1e100 [m/s] (inf for no bound)"),
        (lambda: nh.circle((0, 0), radius=1.0, speed=1e300), "speed=1e300 must be in [1e-100, 1e100] [m/s]"),
        (lambda: LINE.uniform(1e-300), "duration=1e-300 must be >= 2.000e-100 [s] (at most 1e100 m/s)"),
        (lambda: nh.PostureRegulator((0, 0, 0), k1=1e300, k2=1e300, k3=1e300), "k1=1e300 must be <= 1e100"),
        (lambda: nh.DiffDrive(wheel_radius=1e-300, track_width=0.3), "wheel_radius=1e-300 must be in [1e-100, 1e100] [m]"),
        (lambda: nh.PostureRegulator((0, 0, 0)).lyapunov([[0.0, math.nan, 0.0]]), "states[0, 1]=NaN must be finite"),
    ],
)
def test_finite_settings_that_would_overflow_are_refused(call, message):
    # Each once gave a wrong answer without a word: duration 0, NaN accelerations, ω = inf.
    with pytest.raises(nh.InvalidInputError) as info:
        call()
    assert str(info.value) == message


def test_saturating_a_huge_command_scales_it_instead_of_zeroing_it():
    drive = nh.DiffDrive(wheel_radius=0.05, track_width=0.3, wheel_speed_max=10.0)
    v, omega = drive.saturate(1e308, 1e308)
    assert v > 0 and omega / v == pytest.approx(1.0, rel=1e-12)
    assert max(abs(w) for w in drive.wheel_speeds(v, omega)) == pytest.approx(10.0, rel=1e-12)
    assert nh.Robot(drive=drive).saturate(-1e308, 1e300) != [0.0, 0.0]


def write_map(folder, yaml_text: str, image: bytes = b"P5\n2 2\n255\n\x00\xff\xff\xff", name: str = "m.pgm"):
    (folder / name).write_bytes(image)
    path = folder / "m.yaml"
    path.write_bytes(yaml_text.encode() if isinstance(yaml_text, str) else yaml_text)
    return path


BASE_YAML = "image: m.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n"


@pytest.mark.parametrize("maxval", [65535, 1000])
def test_16_bit_pgm_maps_are_scaled_by_their_maxval(maxval, tmp_path):
    # Dark pixels are occupied: 15 % of maxval is p = 0.85 > occupied_thresh; full maxval is free.
    dark, light = int(0.15 * maxval), maxval
    pixels = np.array([[dark, light], [light, dark]], dtype=">u2").tobytes()
    path = write_map(tmp_path, BASE_YAML, b"P5\n2 2\n%d\n" % maxval + pixels)
    # Row 0 of the grid is the image's bottom row.
    np.testing.assert_array_equal(nh.maps.load_map(path).cells(), [[0, 1], [1, 0]])


def test_16_bit_png_maps_are_scaled(tmp_path):
    from PIL import Image

    Image.fromarray(np.array([[10000, 65535], [65535, 10000]], dtype=np.uint16)).save(tmp_path / "m.png")
    path = write_map(tmp_path, BASE_YAML.replace("m.pgm", "m.png"), (tmp_path / "m.png").read_bytes(), "m.png")
    np.testing.assert_array_equal(nh.maps.load_map(path).cells(), [[0, 1], [1, 0]])


LAUGHS = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]\n" for i in range(8)
)


@pytest.mark.parametrize(
    ("yaml_text", "image", "message"),
    [
        (LAUGHS + "image: m.pgm\n", None, "not valid YAML (aliases (*name) are not allowed in a map file (line 2))"),
        (BASE_YAML + "negate: 2\n", None, "negate=2 must be 0 or 1"),
        (BASE_YAML + "negate: -1\n", None, "negate=-1 must be 0 or 1"),
        (BASE_YAML + "occupied_tresh: 0.6\n", None, "unknown field 'occupied_tresh'; allowed: image, mode, resolution, "
                                                    "origin, negate, occupied_thresh, free_thresh"),
        (b"image: m.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0] # \xff\n", None, "not UTF-8 text (byte 55)"),
        (BASE_YAML.replace("0.1", "1" * 400), None, "resolution=" + "1" * 57 + "... must be a finite number of metres "
                                                                              "per cell"),
        (BASE_YAML, b"P5\n2 2\n0\n\x00\x00\x00\x00", "image 'm.pgm' cannot be read"),
        (BASE_YAML, b"P5\n20000 20000\n255\n\x00", "image 'm.pgm' cannot be read"),
        (BASE_YAML, b"P5\nbroken", "image 'm.pgm' cannot be read"),
    ],
)
def test_hostile_map_files_are_refused_by_name(yaml_text, image, message, tmp_path):
    path = write_map(tmp_path, yaml_text, *(() if image is None else (image,)))
    with pytest.raises(nh.InvalidInputError) as info:
        nh.maps.load_map(path)
    assert str(info.value).startswith(f"{path}: {message}")


def test_the_cli_exits_2_on_hostile_scenarios(tmp_path):
    from nonholo.cli import main

    cases = {
        "kind.toml": b'map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\n[controller]\nkind = ["mpc"]\n',
        "inline.toml": b'map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\ncontroller = {kind = {a = 1}}\n',
        "latin1.toml": b'map = "office" # caf\xe9\n',
    }
    for name, text in cases.items():
        (tmp_path / name).write_bytes(text)
        assert main(["run", str(tmp_path / name), "--out", str(tmp_path / "out")]) == 2, name


def test_a_grid_too_large_for_memory_is_an_error_naming_its_size():
    # Under a 3 GB address-space limit the 20000² grid fits, its inflation does not: an error,
    # not an abort of the process.
    import subprocess
    import sys

    code = """
import resource
resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
import numpy as np
import nonholo as nh
grid = nh._core.OccupancyGrid(np.zeros((20000, 20000), dtype=np.uint8), resolution=0.05, origin=[0.0, 0.0, 0.0])
try:
    grid.inflated(0.3)
except nh.InvalidInputError as error:
    print(error)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-500:]
    assert result.stdout.startswith("size=20000x20000 cells must be a grid that fits in memory"), result.stdout


def test_an_mpc_on_a_robot_started_faster_than_its_v_max_solves_every_tick():
    # Starting at 2 m/s on a robot of 0.5 m/s that may change its speed by 1e-5 m/s per tick:
    # the actuators bring the speed within v_max at once (the rates give way to the bounds), and
    # the MPC counts its previous command as clamped there, so its QP stays feasible (it was
    # infeasible at every tick, no command within both the bound and a rate step of 2 m/s).
    robot = nh.Robot(v_max=0.5, a_max=5e-4)
    run = nh.simulate(nh.MpcTracker(LINE, robot=robot), reference=LINE, initial=(0.0, 0.0, 0.0, 2.0), duration=0.5)
    assert run.metrics.solver_failures == 0 and set(run.solver_status) == {"Solved"}
    assert np.all(np.abs(run.commands[:, 0]) <= 0.5) and np.all(np.abs(run.states[1:, 3]) <= 0.5)
    assert np.all(np.abs(np.diff(run.limited[:, 0])) <= 5e-4 * 0.02 * (1 + 1e-9)), "then within its rate"


@pytest.mark.parametrize("budget", [{"max_iterations": 1}, {"time_limit": 1e-12}])
def test_an_mpc_over_its_budget_at_every_tick_counts_each_and_stays_within_the_robot(budget):
    robot = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
    run = nh.simulate(nh.MpcTracker(LINE, robot=robot, **budget), reference=LINE, duration=2.0)
    assert run.metrics.solver_failures == len(run.t) and run.solver_failed.all()
    assert np.all(np.abs(run.commands) <= [1.0, 2.0])


def test_each_period_reports_its_qps_status_and_iterations():
    robot = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
    capped = nh.simulate(nh.MpcTracker(LINE, robot=robot, horizon=20, max_iterations=10), reference=LINE,
                         initial=(0.05, -0.05, 0.1, 0.0))
    status = np.array(capped.solver_status)
    assert set(status) == {"MaxIterations", "Solved"}, "a cap of 10 stops some ticks (8 to 16 solve one)"
    assert np.array_equal(capped.solver_failed, status == "MaxIterations")
    assert np.all((capped.solver_iterations >= 1) & (capped.solver_iterations <= 10))
    assert np.all(capped.solver_iterations[status == "MaxIterations"] == 10)
    table = capped.columns()
    assert list(table["solver_status"][1]) == list(status) and table["solver_iterations"][1] is capped.solver_iterations
    plain = nh.simulate(nh.KanayamaTracker(LINE, robot=robot), reference=LINE)
    assert set(plain.solver_status) == {""} and not plain.solver_iterations.any() and not plain.solver_failed.any()


def test_a_scenario_gives_its_mpc_a_budget_and_the_navigator_counts_the_ticks_over_it(tmp_path):
    from nonholo.scenario import load_scenario

    example = (ROOT / "examples" / "03_maze.toml").read_text()
    for budget, failing in [("max_iterations = 1", True), ("max_iterations = 100\ntime_limit = 1.0", False)]:
        path = tmp_path / "maze.toml"
        path.write_text(example.replace("max_time = 200.0", "max_time = 3.0").replace('kind = "mpc"', f'kind = "mpc"\n{budget}'))
        run = navigate(load_scenario(path))
        assert run.metrics()["solver_failures"] == run.solver_failed.sum() and run.solver_failed.any() == failing, budget
        tracked = np.array([status != "" for status in run.solver_status])
        assert np.array_equal(tracked, run.solver_iterations > 0) and tracked.any()
        if failing:  # every tick of the MPC (tracking, and the planning period that starts it)
            modes = np.array(run.modes)
            assert run.solver_failed[modes == "track"].all() and not run.solver_failed[modes == "turn"].any()
            assert np.all(np.abs(run.limited) <= [0.5, 1.0])


def test_the_cli_refuses_an_empty_out_and_says_when_it_replaces_files(tmp_path, capsys):
    from nonholo.cli import main

    assert main(["demo", "--out", ""]) == 2
    assert capsys.readouterr().err.strip() == "nonholo demo: --out='' must name a folder"
    example = str(tmp_path / "out")
    from conftest import ROOT

    scenario = str(ROOT / "examples" / "04_parking.toml")
    assert main(["run", scenario, "--out", example]) == 0
    capsys.readouterr()
    assert main(["run", scenario, "--out", example]) == 0
    assert f"replacing run.png, run.csv, metrics.json of an earlier run in {example}" in capsys.readouterr().err


def test_a_time_a_rounding_past_the_end_samples_the_end():
    end = LINE.sample(LINE.duration)
    assert LINE.sample(LINE.duration + 1e-12).x == end.x
    with pytest.raises(nh.InvalidInputError, match=r"^t\[0\]=4.001 must be in \[0, 4.0\] \[s\]$"):
        LINE.sample(4.001)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: nh.plan_flat((0, 0, 0, 0.5), (1e300, 0, 0, 0.5), 10.0), "goal.x=1e300 must be within ±1e100 [m]"),
        (lambda: nh.plan_flat((0, 0, 0, 1e300), (5, 0, 0, 0.5), 10.0), "start.v=1e300 must be <= 1e100 [m/s]"),
        (lambda: nh.FlatnessTracker.from_damping(LINE, zeta=1.0, omega_n=1e300),
         "omega_n=1e300 must be <= 1e50 [rad/s] (k_p = omega_n^2)"),
        (lambda: parse_scenario('map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\nmargin = 1e308\n'
                                '[robot]\nradius = 1e308\n', source="s.toml"),
         "s.toml: robot.radius=1e308 must be in [1e-100, 1e100] [m]"),
        (lambda: parse_scenario('map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\n'
                                '[robot]\nv_max = 1e-300\n', source="s.toml"),
         "s.toml: robot.v_max=1e-300 must be >= 1e-100 [m/s] (inf for no bound)"),
    ],
)
def test_errors_name_the_parameter_that_is_wrong(call, message):
    # Each once blamed another one: tf, kpx=inf, robot.radius=inf, or none at all.
    with pytest.raises(nh.InvalidInputError) as info:
        call()
    assert str(info.value) == message


def test_the_demo_names_its_own_options(capsys, tmp_path):
    from nonholo.cli import main

    assert main(["demo", "--park-time", "nan", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == "nonholo demo: --park-time=nan must be a finite number >= 0 [s]"


@pytest.mark.parametrize(("period", "max_time"), [(60.0, 60.0), (0.02, 1.0), (0.3, 1.0)])
def test_a_run_records_nothing_past_max_time(period, max_time, tmp_path):
    text = (f'map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [14.0, 8.0, 0.0]\nperiod = {period}\n'
            f'max_time = {max_time}\n')
    result = navigate(parse_scenario(text, source="s.toml", folder=tmp_path))
    assert result.status == "failed" and result.failure == f"not parked after max_time={max_time!r} s"
    assert result.t[-1] <= max_time + 1e-9


@pytest.mark.parametrize(
    ("table", "field"),
    [("[robot]\nv_max = " + "1" * 400, "robot.v_max"), ('[controller]\nkind = "kanayama"\nkx = ' + "1" * 400, "controller.kx"),
     ("period = " + "1" * 400, "period")],
)
def test_integers_too_large_for_a_float_are_refused_in_scenarios(table, field, tmp_path):
    text = f'map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\n{table}\n'
    with pytest.raises(nh.InvalidInputError) as info:
        navigate(parse_scenario(text, source="s.toml", folder=tmp_path))
    assert str(info.value) == f"s.toml: {field}={'1' * 57}... must be a number within the floats' range"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: nh.plan_flat((0, 0, 0, 0.5), (3, 1, 0, 0.5), 10.0).rescaled(v_max=2.2e-309, omega_max=1.0),
         "v_max=2.2e-309 must be in [1e-100, 1e100] [m/s]"),
        (lambda: nh.plan_flat((0, 0, 0, 0.5), (3, 1, 0, 0.5), 10.0).rescaled(v_max=1.0, omega_max=5e-324),
         "omega_max=5e-324 must be in [1e-100, 1e100] [rad/s]"),
        (lambda: nh.plan_flat((0, 0, 0, 0), (1, 1, 0, 0), 5.0, rest_acceleration=2.2e-309),
         "rest_acceleration=2.2e-309 must be in [1e-100, 1e100] [m/s^2]"),
        (lambda: nh._core.OccupancyGrid(np.zeros((2, 2, 0), dtype=np.uint8), resolution=0.1, origin=[0, 0, 0]),
         "cells, an array of shape (2, 2, 0) and dtype uint8, must be a 2-D uint8 array (height, width) of cell codes"),
        (lambda: nh._core.OccupancyGrid("x", resolution=0.1, origin=[0, 0, 0]),
         "cells, a str, must be a 2-D uint8 array (height, width) of cell codes"),
    ],
)
def test_subnormal_bounds_and_malformed_grids_are_refused_by_name(call, message):
    with pytest.raises(nh.InvalidInputError) as info:
        call()
    assert str(info.value) == message


def test_a_rest_acceleration_too_small_to_start_forward_is_blamed_with_the_others():
    with pytest.raises(nh.InfeasibleError, match="change tf, the boundary speeds or rest_acceleration"):
        nh.plan_flat((0, 0, 0, 0), (1, 1, 0, 0), 5.0, rest_acceleration=1e-10)


def test_a_flat_plan_that_reverses_is_refused_as_a_cusp():
    """Start and goal at rest facing +x, the goal 1 m behind: the flat outputs stop and reverse
    (the heading of the motion flips by π while ω = 0): no unicycle follows that."""
    with pytest.raises(nh.InfeasibleError, match=r"stops and reverses at t=0\.\d+ s \(a cusp"):
        nh.plan_flat((0, 0, 0, 0), (-1, 0, 0, 0), 5, basis="quintic")


SWEEP = 'runs = 2\n{top}\n[case]\nreference = "straight"\npark_time = 2.0\n{case}\n[vary]\n{vary}\n'
TUNE = ('[case]\nreference = "straight"\npark_time = 2.0\n{case}\n[case.controller]\nkind = "kanayama"\n[tune]\n'
        'gains = ["controller"]\ntrials = 2\ntrain_seeds = 1\ntest_seeds = 1\n{tune}\n[tune.cost]\n{cost}\n')
KIND = '"controller.kind" = ["kanayama"]'
HOSTILE_FILES = {
    "first_seed past 2^64": ("sweep", SWEEP.format(top="first_seed = 18446744073709551615", case="", vary=KIND),
                             "first_seed=18446744073709551615 must be an integer in [0, 18446744073709551614]"),
    "a date as a value": ("sweep", SWEEP.format(top="", case="", vary='"controller.kx" = [1979-05-27]'),
                          "vary.controller.kx[0]=1979-05-27 is a date or time, which no field takes"),
    "a nesting bomb in a sweep": ("sweep", "x = " + "[" * 2000 + "]" * 2000 + "\n", "tables or arrays nest deeper than 16"),
    "a nesting bomb in a scenario": ("run", "x = " + "[" * 2000 + "]" * 2000 + "\n", "tables or arrays nest deeper than 16"),
    "1e7 settings": ("sweep", SWEEP.format(top="", case="", vary="\n".join(
        f'"{k}" = [{", ".join(str(1 + i / 10) for i in range(10))}]' for k in
        ("controller.kx", "controller.ky", "controller.ktheta", "park.k1", "park.k2", "park.k3", "park_time"))),
        "vary gives 1e+07 settings (the product of its lists' lengths); at most 100000"),
    "noise past 1e100": ("sweep", SWEEP.format(top="", case="[case.noise]\ninput = [1e300, 0.0]", vary=KIND),
                         "noise.input[0]=1e300 must be <= 1e100 [m/s, rad/s]"),
    "optuna's seed range": ("tune", TUNE.format(case="", tune="seed = 4294967296", cost="rms_tracking_error = 1.0"),
                            "tune.seed=4294967296 must be an integer in [0, 4294967295]"),
    "nested gains": ("tune", TUNE.format(case="", tune="", cost="rms_tracking_error = 1.0").replace(
        'gains = ["controller"]', 'gains = [["controller"]]'),
        "tune.gains=[['controller']] must list 'controller', 'park' or both"),
    "a huge failure weight": ("tune", TUNE.format(case="", tune="", cost="failure = 1e308"),
                              "tune.cost.failure=1e+308 must be a weight in [0, 1e+100]"),
    "a NaN weight": ("tune", TUNE.format(case="", tune="", cost="rms_tracking_error = nan"),
                     "tune.cost.rms_tracking_error=nan must be a weight in [0, 1e+100]"),
    "a NaN offset": ("tune", TUNE.format(case="", tune="offsets = [[nan, 0.0, 0.0]]", cost="failure = 1.0"),
                     "tune.offsets[0]=[nan, 0.0, 0.0] must be [dx, dy, dtheta], each finite"),
    "1e9 training seeds": ("tune", TUNE.format(case="", tune="", cost="failure = 1.0").replace(
        "train_seeds = 1", "train_seeds = 1000000000"), "tune.train_seeds=1000000000 must be an integer in [1, 100000]"),
    "noise past 1e100 in a tuning": ("tune", TUNE.format(case="[case.noise]\ninput = [1e300, 0.0]", tune="",
                                                          cost="failure = 1.0"),
                                     "noise.input[0]=1e300 must be <= 1e100 [m/s, rad/s]"),
}


@pytest.mark.parametrize(("command", "text", "message"), HOSTILE_FILES.values(), ids=HOSTILE_FILES.keys())
def test_hostile_sweep_tune_and_scenario_files_exit_2_with_one_line_naming_the_field(command, text, message, tmp_path, capsys):
    from nonholo.cli import main

    path = tmp_path / "file.toml"
    path.write_text(text)
    assert main([command, str(path), "--out", str(tmp_path / "out"), *(["--quiet"] if command != "run" else [])]) == 2
    err = capsys.readouterr().err.strip()  # a sweep names the setting too: "(setting 0: ...)"
    assert err.startswith(f"nonholo {command}: {path}") and err.endswith(f": {message}") and "\n" not in err, err


def test_a_sweep_resumed_from_an_edited_table_is_refused_by_line(tmp_path, capsys):
    from nonholo.cli import main

    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.format(top="", case="", vary='"controller.kind" = ["kanayama", "lqr"]'))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 0
    runs = out / "runs.csv"
    lines = runs.read_text().splitlines()
    for edited in (lines[2].replace("0,", "x,", 1), lines[2].rsplit(",", 1)[0] + ",abc"):
        runs.write_text("\n".join([*lines[:2], edited, *lines[3:]]) + "\n")
        capsys.readouterr()
        assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
        assert f"{runs}, line 3, is not a run of this sweep" in capsys.readouterr().err


def test_seeds_past_int64_reach_the_tables(tmp_path):
    from nonholo.cli import main
    from nonholo.tables import read_csv

    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.format(top="first_seed = 18446744073709551614", case="", vary=KIND))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    _, rows = read_csv(tmp_path / "out" / "runs.csv")
    assert [int(r["seed"]) for r in rows] == [2**64 - 2, 2**64 - 1]
