"""Navigation end to end: every example scenario parks without touching the map, with and
without noise; replanning around an obstacle that appears; pinned scenario errors."""

import dataclasses
import json
import subprocess
import sys

import nonholo as nh
import numpy as np
import pytest
from conftest import ROOT
from nonholo.maps import Map, builtin_map
from nonholo.nav import navigate
from nonholo.scenario import default_scenario, load_scenario, parse_scenario

SCENARIOS = sorted(p for p in (ROOT / "examples").glob("[0-9][0-9]_*.toml") if p.suffixes == [".toml"])  # not sweeps


def clearance(result) -> float:
    """Smallest distance from the robot's disc to a blocked cell's square of the final map
    (the appeared obstacles included), over the whole run: an independent check."""
    grid = result.final_map
    blocked = np.argwhere(grid.cells() != 0)  # (row, col)
    res = grid.resolution
    x0, _, y0, _ = grid.extent()
    centres = np.column_stack([x0 + (blocked[:, 1] + 0.5) * res, y0 + (blocked[:, 0] + 0.5) * res])
    worst = np.inf
    for x, y in result.states[::5, :2]:
        near = centres[np.abs(centres[:, 0] - x) < 1.0]
        near = near[np.abs(near[:, 1] - y) < 1.0]
        if len(near):
            dx = np.maximum(np.abs(near[:, 0] - x) - res / 2, 0)
            dy = np.maximum(np.abs(near[:, 1] - y) - res / 2, 0)
            worst = min(worst, float(np.min(np.hypot(dx, dy))))
    return worst - result.scenario.robot.radius


def quiet(scenario):
    return dataclasses.replace(scenario, input_noise=(0.0, 0.0), measurement_noise=(0.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize("noise", [True, False], ids=["noisy", "noise-free"])
@pytest.mark.parametrize("path", [*SCENARIOS, None], ids=[p.name for p in SCENARIOS] + ["default"])
def test_every_scenario_parks_without_touching_the_map(path, noise):
    scenario = default_scenario() if path is None else load_scenario(path)
    result = navigate(scenario if noise else quiet(scenario))
    m = result.metrics()
    assert result.status == "done", m
    assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert clearance(result) > 0.0, "the robot's disc touched an obstacle"
    assert result.modes[0] == "plan" and result.modes[-1] == "done" and "track" in result.modes


@pytest.mark.parametrize("timing", ["optimal", "lecture"])
@pytest.mark.parametrize("controller", list(nh.TRACKERS))
def test_the_default_scenario_parks_with_every_tracker_and_timing_under_noise(controller, timing):
    """Parking stops translating once the noisy estimate is within 0.6 of the position tolerance
    and goes on until it leaves the tolerance: one estimate just inside the tolerance no longer
    ends a run whose true position is outside it."""
    scenario = dataclasses.replace(default_scenario(), controller=controller, gains={}, timing=timing)
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done", m
    assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert clearance(result) > 0.0


def test_an_obstacle_on_the_plan_makes_it_replan_around():
    scenario = load_scenario(ROOT / "examples" / "05_replan.toml")
    result = navigate(scenario)
    reasons = [p.reason for p in result.plans]
    assert reasons[0] == "start" and "obstacle on the plan" in reasons
    obstacle = scenario.obstacles[0]
    gap = np.hypot(result.states[:, 0] - obstacle.x, result.states[:, 1] - obstacle.y) - obstacle.radius
    assert gap.min() > scenario.robot.radius
    # The first plan went through the obstacle; the one made when it appeared does not.
    first = result.plans[0].reference.sample(np.linspace(0, result.plans[0].reference.duration, 2000))
    assert np.min(np.hypot(first.x - obstacle.x, first.y - obstacle.y)) < obstacle.radius + scenario.robot.radius
    replan = next(p for p in result.plans if p.reason == "obstacle on the plan")
    assert replan.t == pytest.approx(obstacle.t, abs=scenario.period)


def test_a_fast_robot_replans_in_motion_onto_paths_it_must_enter_slower():
    """At v_max = 2 m/s the robot strays and replans at speeds the new path's start does not
    allow (its curvature there caps V at omega_max/κ): the plan starts at the fastest speed the
    bounds allow and the tracker brakes to it, instead of the navigator failing; the collision
    monitor brakes where the robot could not stop short of a wall."""
    base = default_scenario()
    scenario = dataclasses.replace(base, robot=base.robot.replace(v_max=2.0))
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done", m
    assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert clearance(result) > 0.0
    entered_slower = []
    for plan in result.plans[1:]:
        speed_then = result.estimates[np.argmin(np.abs(result.t - plan.t)), 3]
        entry = plan.reference.sample(np.array([0.0])).v[0]
        entered_slower.append(entry < min(speed_then, 0.9 * 2.0) - 1e-6)
    assert any(entered_slower), "no replan had to start slower than the robot drove"
    assert "obstacle ahead" in [p.reason for p in result.plans]


def test_a_goal_that_no_spline_reaches_along_its_heading_is_reached_along_the_a_star_path():
    """0.35 m below the maze's top edge, facing down, reached from below: a spline arriving
    along that heading loops over the goal into the edge's margin. The plan arrives along the A*
    path instead (heading up) and parking turns the robot about."""
    base = default_scenario()
    scenario = dataclasses.replace(base, map_name="maze", map=builtin_map("maze"), start=(5.7447, 6.1727, -2.8776),
                                   goal=(5.0655, 9.6476, -1.2808), controller="lqr", gains={}, obstacles=(),
                                   input_noise=(0.0, 0.0), measurement_noise=(0.0,) * 4)
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done", m
    assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert clearance(result) > 0.0
    first = result.plans[0].reference
    arrival = first.sample(np.array([first.duration])).theta[0]
    assert abs(nh.wrap_angle(arrival - scenario.goal[2])) > 1.0, "the first plan arrives along the A* path"
    assert "park" in result.modes


def test_a_replan_half_a_metre_short_of_the_goal_arrives_along_the_a_star_path():
    """Replanning at 1 m/s heading north 0.5 m below a goal facing back south-west: no spline
    makes that U-turn clear of the maze's walls, and the A* path is shorter than the lead used
    for its arrival direction, so it arrives toward the goal along the whole of it. (On the way
    the lecture's law, which does not bound the deceleration, still lets the robot graze a wall
    by a few centimetres: the clearance is not asserted here.)"""
    base = default_scenario()
    scenario = dataclasses.replace(base, map_name="maze", map=builtin_map("maze"), start=(8.509, 1.6899, 1.8216),
                                   goal=(9.6436, 6.2369, -2.8017), controller="pure_pursuit", gains={},
                                   timing="lecture", robot=base.robot.replace(v_max=1.1706), obstacles=(),
                                   input_noise=(0.0, 0.0), measurement_noise=(0.0,) * 4)
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done", m
    assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert len(result.plans) > 1


def random_free_pose(rng, grid):
    """A pose whose cell is free on ``grid`` (the map inflated by the robot's radius + margin)."""
    x0, x1, y0, y1 = grid.extent()
    while True:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        cell = grid.grid.cell_of(x, y)
        if cell is not None and grid.cells()[cell[1], cell[0]] == 0:
            return x, y, rng.uniform(-np.pi, np.pi)


def random_tasks():
    """The 30 seeded random tasks of the built-in maps, as (case, scenario): start and goal
    poses (any heading), a tracker, 0.2 to 1.2 m/s, noisy in the even cases."""
    rng = np.random.default_rng(7)
    base = default_scenario()
    maps = {name: builtin_map(name) for name in ("office", "maze", "parking")}
    for case in range(30):
        name = str(rng.choice(list(maps)))
        free = Map(grid=maps[name].grid.inflated(0.25), source=name)
        noisy = case % 2 == 0
        yield case, dataclasses.replace(
            base, map_name=name, map=maps[name], start=random_free_pose(rng, free), goal=random_free_pose(rng, free),
            controller=str(rng.choice(list(nh.TRACKERS))), gains={}, obstacles=(), max_time=300.0,
            robot=base.robot.replace(v_max=float(rng.uniform(0.2, 1.2))),
            input_noise=(0.02, 0.05) if noisy else (0.0, 0.0), measurement_noise=(0.01,) * 4 if noisy else (0.0,) * 4)


# The random task whose robot grazes a wall: test_the_mpc_arriving_fast_by_a_wall_does_not_touch_it.
GRAZES = 18


def test_random_tasks_on_the_built_in_maps_park_without_touching_them():
    """Every random task parks (a start facing away from its path turns in place first,
    instead of being tracked in reverse), and all but one keep off the map."""
    turned = 0
    for case, scenario in random_tasks():
        result = navigate(scenario)
        m = result.metrics()
        assert result.status == "done", (case, scenario.controller, m)
        assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, (case, m)
        if case != GRAZES:
            assert clearance(result) > 0.0, (case, scenario.controller, "the robot's disc touched an obstacle")
        turned += "turn" in result.modes
    assert turned >= 5, "starts facing away from their path turn in place"


@pytest.mark.xfail(strict=True, reason="a known defect (docs/robustness.md): replanning in motion onto a path "
                   "the robot must enter slower leaves it ahead of its reference; G2 replanning is not built")
def test_the_mpc_arriving_fast_by_a_wall_does_not_touch_it():
    """Random task 18: the MPC at 1.16 m/s in the maze, under noise, to a goal 5 cm inside the
    margin's edge facing the wall. The collision monitor's replans in motion start slower than
    the robot, which runs ahead of its reference and overshoots the goal toward the wall: its
    disc touches the wall (by 0.4 cm at the test's seed; in 3 of noise seeds 0-7, by up to 3 cm,
    and in 2 of 8 under the generator before this one)."""
    scenario = next(scenario for case, scenario in random_tasks() if case == GRAZES)
    assert scenario.controller == "mpc" and scenario.map_name == "maze"
    assert clearance(navigate(scenario)) > 0.0


def pursuit_in_the_maze(seed: int):
    """Pure pursuit at 0.36 m/s across the maze under input and measurement noise (a random
    task of an earlier suite)."""
    base = default_scenario()
    return dataclasses.replace(base, map_name="maze", map=builtin_map("maze"),
                               start=(0.3568027877359614, 5.148888202713703, -0.21233380514734268),
                               goal=(9.171677731928522, 6.292262544910105, 0.08870378968601944),
                               controller="pure_pursuit", gains={}, obstacles=(), max_time=300.0,
                               robot=base.robot.replace(v_max=0.36021203385784456), input_noise=(0.02, 0.05),
                               measurement_noise=(0.01,) * 4, seed=seed)


def test_a_replan_in_motion_that_no_spline_makes_stops_the_robot_and_plans_again_at_rest():
    """Pure pursuit at 0.36 m/s in the maze under noise, seed 2 (the first of the nine of seeds
    0-89 where it happens): braking before a wall, the replan from the robot's heading finds no
    spline clear of it (the run failed there before). The robot now stops (mode 'stop', zero
    commands), plans again at rest and parks. Pure pursuit runs this close to the walls: its
    disc touches one in 16 of seeds 0-89, by up to 2.5 cm (it cuts corners, and the collision
    monitor acts on the noisy estimate); in 3 the estimate puts its centre on the wall's
    footprint, where it escapes, and 1 of those fails (docs/robustness.md). The clearance is
    not asserted."""
    result = navigate(pursuit_in_the_maze(seed=2))
    m = result.metrics()
    assert result.status == "done" and m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    modes = np.array(result.modes)
    stopping = np.flatnonzero(modes == "stop")
    assert len(stopping) > 0 and np.all(result.commands[stopping] == 0.0)
    after = stopping[-1] + 1
    assert modes[after] == "plan" and np.all(np.abs(result.limited[after - 1]) < nh.AT_REST), "planned at rest"
    assert any(abs(p.t - result.t[after]) < 1e-9 for p in result.plans)


def test_the_collision_monitor_keeps_pure_pursuit_within_its_estimates_noise_of_the_walls():
    """The stop-and-replan test's task over seeds 0-29: pure pursuit cuts the maze's corners,
    and the collision monitor brakes a motion that would put the disc on a blocked cell's
    square (it checked the centre against the footprint map's cells, which let the disc
    overlap a wall by up to a cell's diagonal: 6.5 cm at seed 9). What overlap is left comes
    from acting on an estimate with 1 cm of noise: at most 2.5 cm here."""
    overlaps = [clearance(navigate(pursuit_in_the_maze(seed))) for seed in range(30)]
    assert min(overlaps) > -0.03, np.round(overlaps, 3)


def test_a_robot_whose_disc_the_estimate_puts_on_a_wall_escapes_and_parks():
    """The stop-and-replan test's task at seed 15 (one of the three of seeds 0-89 where it happens):
    the estimate puts the robot's disc on a wall, where no plan starts; the robot drives straight
    away from it at a quarter of v_max, then plans again and parks."""
    scenario = pursuit_in_the_maze(seed=15)
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done" and m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    escaping = np.flatnonzero(np.array(result.modes) == "escape")
    assert len(escaping) > 0
    commands = result.commands[escaping]
    assert np.allclose(np.abs(commands[:, 0]), 0.25 * scenario.robot.v_max) and np.all(commands[:, 1] == 0.0)
    assert "plan" in result.modes[escaping[-1]:]


@pytest.mark.parametrize("timing", ["optimal", "lecture"])
def test_a_differential_drive_plans_with_headroom_on_its_wheels_and_parks_off_the_map(timing):
    """The plans keep 0.9 of every bound, the wheel-speed limit too, under either timing (the
    plans ran the wheels at their limit, or past it under the lecture's law, and left the
    trackers no room: of 60 noisy random tasks on a drive 9 failed or touched the map, 14 with
    the lecture's law; 2 and 4 after); the robot parks under noise without touching the map."""
    drive = nh.DiffDrive(wheel_radius=0.05, track_width=0.3, wheel_speed_max=14.0)
    robot = nh.Robot(v_max=0.8, omega_max=1.0, a_max=0.5, omega_dot_max=2.0, radius=0.2, drive=drive)
    scenario = dataclasses.replace(default_scenario(), robot=robot, controller="lqr", gains={}, timing=timing)
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done" and m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert clearance(result) > 0.0
    for plan in result.plans:
        ref = plan.reference.sample(np.linspace(0.0, plan.reference.duration, 4000))
        wheels = np.abs(ref.v[:, None] + np.array([-1, 1]) * 0.15 * ref.omega[:, None]) / 0.05
        assert wheels.max() <= 0.9 * 14.0 * (1 + 1e-9), wheels.max()
        assert wheels.max() >= 0.85 * 14.0, "the wheels bind the plan"


def test_the_lecture_rescaling_is_the_navigators_other_timing():
    """With timing = "lecture" every plan keeps 0.9·v_max and 0.9·omega_max at every sample but
    ends moving (the lecture's law does not bound a); the robot still parks."""
    scenario = dataclasses.replace(default_scenario(), timing="lecture")
    result = navigate(scenario)
    m = result.metrics()
    assert result.status == "done" and m["timing"] == "lecture", m
    assert m["final_position_error"] < 0.05 and m["final_heading_error"] < 0.05, m
    assert clearance(result) > 0.0
    for plan in result.plans:
        ref = plan.reference.sample(np.linspace(0.0, plan.reference.duration, 4000))
        assert np.max(np.abs(ref.v)) <= 0.9 * scenario.robot.v_max * (1 + 1e-9)
        assert np.max(np.abs(ref.omega)) <= 0.9 * scenario.robot.omega_max * (1 + 1e-9)
        assert ref.v[-1] > 0.05
    optimal = navigate(default_scenario()).plans[0].reference
    assert optimal.sample(np.array([optimal.duration])).v[0] == pytest.approx(0.0, abs=1e-9)


BASE = 'map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [14.0, 8.0, 0.0]\n'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('start = [1.0, 1.0, 0.0]\ngoal = [14.0, 8.0, 0.0]\n',
         "s.toml: missing field 'map' (a built-in map 'office', 'maze', 'parking' or a map_server YAML path)"),
        ('map = "office"\nstart = [1.0, 1.0, 0.0]\n', "s.toml: missing field 'goal' (expected [x, y, theta])"),
        (BASE + "robto = 1\n", "s.toml: unknown field 'robto'; allowed: controller, goal, map, margin, max_time, noise, "
                               "obstacles, park, period, replan, robot, seed, start, timing, tolerance"),
        (BASE + 'timing = "fast"\n', "s.toml: timing='fast' must be one of 'optimal', 'lecture'"),
        (BASE + "[robot]\nv_max = \"fast\"\n", "s.toml: robot.v_max='fast' must be a number"),
        (BASE + "[robot]\nradiuss = 0.2\n", "s.toml: unknown field 'robot.radiuss'; allowed: a_max, omega_dot_max, "
                                            "omega_max, radius, track_width, v_max, wheel_radius, wheel_speed_max"),
        (BASE + "[robot]\nv_max = 0.0\n", "s.toml: robot.v_max=0.0 must be > 0 [m/s] (inf for no bound)"),
        (BASE + "[robot]\nwheel_speed_max = 10.0\n",
         "s.toml: robot.wheel_speed_max needs robot.wheel_radius and robot.track_width (a differential drive)"),
        (BASE + "[robot]\nwheel_radius = 0.05\ntrack_width = -0.3\n", "s.toml: robot.track_width=-0.3 must be > 0 [m]"),
        (BASE + '[controller]\nkind = "pid"\n',
         "s.toml: controller.kind='pid' must be one of 'flatness', 'pure_pursuit', 'regulated_pure_pursuit', 'lqr', "
         "'kanayama', 'mpc'"),
        ('map = "mall.yaml"\nstart = [1.0, 1.0, 0.0]\ngoal = [14.0, 8.0, 0.0]\n',
         "s.toml: map='mall.yaml' is neither a built-in map ('office', 'maze', 'parking') nor an existing file"),
        (BASE.replace("[1.0, 1.0, 0.0]", "[1.0, 1.0]"), "s.toml: start=[1.0, 1.0] must be [x, y, theta]"),
        (BASE + "[[obstacles]]\nt = 1.0\nx = 2.0\ny = 2.0\n", "s.toml: missing field 'obstacles[0].radius' (a number)"),
        ("map = \n", "s.toml: not valid TOML"),
    ],
)
def test_bad_scenarios_name_the_file_and_the_field(text, message, tmp_path):
    with pytest.raises(nh.InvalidInputError) as info:
        parse_scenario(text, source="s.toml", folder=tmp_path)
    assert str(info.value).startswith(message)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (BASE + 'timing = "lecture"\n[robot]\nomega_max = inf\n', "s.toml: robot.omega_max=inf must be finite [rad/s]"),
        (BASE + '[controller]\nkind = "lqr"\nq = [nan, 1.0, 1.0]\n', "s.toml: controller.q[0]=NaN must be finite and > 0"),
        (BASE + '[controller]\nkind = "lqr"\nq = [1.0, 1.0]\n', "s.toml: controller.q=[1.0, 1.0] must be a list of 3 numbers"),
        (BASE + '[controller]\nkind = "kanayama"\nkx = "a"\n', "s.toml: controller.kx='a' must be a number"),
        (BASE + '[controller]\nkind = "mpc"\nhorizon = 2.5\n', "s.toml: controller.horizon=2.5 must be an integer >= 1"),
        (BASE + '[controller]\nkind = "mpc"\nhorizon = 0\n', "s.toml: controller.horizon=0 must be >= 1 [control periods]"),
        (BASE + '[controller]\nkind = "mpc"\nnonlinear = 1\n', "s.toml: controller.nonlinear=1 must be true or false"),
        (BASE + "[park]\nk1 = -1.0\n", "s.toml: park.k1=-1.0 must be finite and > 0"),
        (BASE + "[noise]\ninput = [-0.1, 0.0]\n", "s.toml: noise.input[0]=-0.1 must be >= 0 [m/s, rad/s]"),
        (BASE + "[replan]\ndeviation = 0.0\n", "s.toml: replan.deviation=0.0 must be > 0 [m]"),
        (BASE + "margin = inf\n", "s.toml: margin=inf must be finite [m]"),
        (BASE + "max_time = inf\n", "s.toml: max_time=inf must be finite [s]"),
        (BASE + "tolerance = [0.0, 0.1]\n", "s.toml: tolerance[0]=0.0 must be > 0 [m]"),
        (BASE + "period = 1000.0\n", "s.toml: period=1000.0 must be <= max_time=120.0 [s]"),
        (BASE + "period = 1e-300\n", "s.toml: period=1e-300 must be >= 1.200e-5 [s] (120.0 s in at most 10000000 steps)"),
        (BASE + "[[obstacles]]\nt = 1.0\nx = nan\ny = 2.0\nradius = 0.3\n", "s.toml: obstacles[0].x=NaN must be finite"),
    ],
)
def test_bad_values_are_refused_before_the_run_naming_the_file_and_the_field(text, message, tmp_path):
    scenario = parse_scenario(text, source="s.toml", folder=tmp_path)
    with pytest.raises(nh.InvalidInputError) as info:
        navigate(scenario)
    assert str(info.value) == message


def test_a_malformed_map_file_is_reported_with_the_scenario(tmp_path):
    (tmp_path / "m.yaml").write_text("resolution: 0.05\n")
    with pytest.raises(nh.InvalidInputError, match=r"^s.toml: map: .*m.yaml: missing field 'image'"):
        parse_scenario('map = "m.yaml"\nstart = [0.5, 0.5, 0]\ngoal = [1, 1, 0]\n', source="s.toml", folder=tmp_path)


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ((3.0, 2.5, 0.0), (14.0, 8.0, 0.0), "nonholo/scenarios/office.toml: start=(3.0, 2.5) must be in free space at "
                                            "least radius + margin = 0.25 m from obstacles and the map's edge"),
        ((1.0, 1.0, 0.0), (14.0, 9.95, 0.0), "nonholo/scenarios/office.toml: goal=(14.0, 9.95) must be in free space"),
        ((1.0, 1.0, 0.0), (40.0, 8.0, 0.0), "nonholo/scenarios/office.toml: goal=(40.0, 8.0) must be inside the map"),
    ],
)
def test_start_or_goal_in_an_obstacle_is_refused(start, goal, message):
    scenario = dataclasses.replace(default_scenario(), start=start, goal=goal)
    with pytest.raises(nh.InvalidInputError) as info:
        navigate(scenario)
    assert str(info.value).startswith(message)


def test_nonholo_run_writes_figure_metrics_and_animation(tmp_path):
    out = tmp_path / "run"
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "run", str(ROOT / "examples" / "04_parking.toml"),
                          "--out", str(out), "--animate", "--mcap"], capture_output=True, text=True, check=True)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "done" and "final_position_error" in run.stdout
    assert metrics["units"]["final_position_error"] == "m" and metrics["units"]["time"] == "s"
    assert (out / "run.csv").read_text().startswith("# units: t [s], x [m], y [m], theta [rad], v [m/s]")
    assert (out / "run.png").stat().st_size > 20_000
    assert (out / "run.gif").read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    assert (out / "bag" / "bag.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n" and (out / "bag" / "metadata.yaml").exists()


def test_nonholo_run_overrides_tracker_timing_and_seed(tmp_path):
    command = [sys.executable, "-m", "nonholo.cli", "run", str(ROOT / "examples" / "04_parking.toml"), "--out", str(tmp_path)]
    run = subprocess.run([*command, "--controller", "kanayama", "--timing", "lecture", "--seed", "7"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert (metrics["controller"], metrics["timing"], metrics["seed"], metrics["status"]) == ("kanayama", "lecture", 7, "done")
    assert "tracker kanayama, timing lecture, seed 7" in run.stdout
    for flag, value, message in [("--seed", "-1", "argument --seed: seed='-1' must be an integer >= 0"),
                                 ("--controller", "pid", "argument --controller: invalid choice: 'pid'")]:
        bad = subprocess.run([*command, flag, value], capture_output=True, text=True)
        assert bad.returncode == 2 and message in bad.stderr


def test_nonholo_run_default_scenario(tmp_path):
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "run", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "obstacle on the plan" in run.stdout
    bad = subprocess.run([sys.executable, "-m", "nonholo.cli", "run", str(tmp_path / "none.toml")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.strip() == f"nonholo run: scenario file '{tmp_path / 'none.toml'}' does not exist"


def test_regulated_pure_pursuit_cuts_pure_pursuits_corner_error_on_the_maze():
    """The maze's corners: plain pursuit's arc to a point ahead cuts them by about ℓ²κ/2; the
    regulated one's lookahead shrinks with the speed the time-optimal reference slows to."""
    from nonholo.scenario import load_scenario

    maze = load_scenario(ROOT / "examples" / "03_maze.toml")
    plain, regulated = (navigate(dataclasses.replace(maze, controller=kind, gains={})).metrics()
                        for kind in ("pure_pursuit", "regulated_pure_pursuit"))
    assert plain["status"] == regulated["status"] == "done"
    assert regulated["max_tracking_error"] < 0.8 * plain["max_tracking_error"], (regulated, plain)
    assert regulated["rms_tracking_error"] < plain["rms_tracking_error"]
