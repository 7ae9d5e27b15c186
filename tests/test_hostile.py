"""Hostile input (issue 16): what once crashed, hung or returned NaN now gives a result or a
typed error naming the parameter."""

import math

import nonholo as nh
import numpy as np
import pytest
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
