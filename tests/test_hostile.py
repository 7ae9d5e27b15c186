"""Hostile input (issue 16): what once crashed, hung or returned NaN now gives a result or a
typed error naming the parameter."""

import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.nav import navigate
from nonholo.scenario import parse_scenario


def test_lqr_weights_near_the_ends_of_the_floats_give_the_same_gains():
    # Only the ratios of Q and R matter: scaled by 1e299 or 1e-299 the command is the same.
    reference = nh.circle((0.0, 0.0), radius=1.0, speed=0.5, laps=1.0)
    state = (0.1, -1.05, 0.2, 0.4)
    base = nh.LqrTracker(reference, q=(10.0, 10.0, 1.0), r=(1.0, 1.0)).law(2.0, state)
    for scale in (1e299, 1e-299):
        law = nh.LqrTracker(reference, q=(10 * scale, 10 * scale, scale), r=(scale, scale)).law(2.0, state)
        assert law == pytest.approx(base, rel=1e-12)
    command = nh.LqrTracker(reference, q=(1e300,) * 3).command(2.0, state)
    assert all(math.isfinite(c) for c in command)


def test_a_scenario_with_huge_lqr_weights_runs_instead_of_panicking(tmp_path):
    text = ('map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [3.0, 1.0, 0.0]\nmax_time = 30.0\n'
            '[controller]\nkind = "lqr"\nq = [1e300, 1e300, 1e300]\n')
    result = navigate(parse_scenario(text, source="s.toml", folder=tmp_path))
    assert result.status == "done", result.failure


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
