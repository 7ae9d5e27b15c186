"""Models from Python against closed forms written here."""

import math

import nonholo as nh
import numpy as np
import pytest


def test_wrap_angle_is_the_exact_remainder_at_any_magnitude(rng):
    # IEEE remainder by the same float 2π, computed exactly by the math library, in [-π, π].
    angles = np.concatenate([rng.uniform(-10, 10, 200), rng.uniform(-1e6, 1e6, 200),
                             10.0 ** rng.uniform(10, 300, 200) * rng.choice([-1, 1], 200),
                             [0.0, math.pi, -math.pi, 3 * math.pi, 1e298, -7e283, 2 * math.pi]])
    for a in angles:
        wrapped = nh.wrap_angle(float(a))
        expected = math.remainder(float(a), 2 * math.pi)
        expected = -math.pi if expected == math.pi else expected
        assert -math.pi <= wrapped < math.pi
        assert wrapped == pytest.approx(expected, abs=1e-15), a


def test_unicycle_exact_step_is_the_arc(rng):
    for _ in range(200):
        x, y, th = rng.uniform(-3, 3, 3)
        v, w, h = rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.01, 1.0)
        nx, ny, nth = nh.unicycle_step([x, y, th], [v, w], h)
        assert nx == pytest.approx(x + v / w * (math.sin(th + w * h) - math.sin(th)), abs=1e-9)
        assert ny == pytest.approx(y - v / w * (math.cos(th + w * h) - math.cos(th)), abs=1e-9)
        fine = [x, y, th]
        for _ in range(50):
            fine = nh.unicycle_step(fine, [v, w], h / 50, method="rk4")
        np.testing.assert_allclose(fine, [nx, ny, nth], atol=1e-10)


def test_extended_exact_step_matches_fine_rk4(rng):
    for _ in range(100):
        state = [*rng.uniform(-3, 3, 3), rng.uniform(-1, 1)]
        control, h = [rng.uniform(-1, 1), rng.uniform(-2, 2)], rng.uniform(0.05, 1.0)
        fine = state
        for _ in range(100):
            fine = nh.extended_step(fine, control, h / 100, method="rk4")
        np.testing.assert_allclose(nh.extended_step(state, control, h), fine, atol=1e-10)


def test_diff_drive_mapping():
    drive = nh.DiffDrive(wheel_radius=0.05, track_width=0.3, wheel_speed_max=10.0)
    left, right = drive.wheel_speeds(0.4, 1.0)
    assert (left, right) == pytest.approx(((0.4 - 0.15) / 0.05, (0.4 + 0.15) / 0.05))
    assert drive.body_velocity(left, right) == pytest.approx([0.4, 1.0])
    v, w = drive.saturate(1.0, 4.0)
    assert max(map(abs, drive.wheel_speeds(v, w))) == pytest.approx(10.0)
    assert w / v == pytest.approx(4.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: nh.unicycle_step([0, 0], [1, 0], 0.1), "state has 2 values, expected 3: [x, y, theta]"),
        (lambda: nh.unicycle_step([0, 0, 0], [1, 0], 0.0), "dt=0.0 must be > 0 [s]"),
        (lambda: nh.unicycle_step([0, 0, 0], [1, float("nan")], 0.1), "input[1]=NaN must be finite"),
        (lambda: nh.extended_step([0, 0, 0, 0], [1, 0], 0.1, method="euler"), "method='euler' must be one of 'exact', 'rk4'"),
        (lambda: nh.DiffDrive(wheel_radius=-0.05, track_width=0.3), "wheel_radius=-0.05 must be > 0 [m]"),
        (lambda: nh.DiffDrive(wheel_radius=0.05, track_width=0.3).wheel_speeds(float("nan"), 0.0), "v=NaN must be finite"),
        (lambda: nh.DiffDrive(wheel_radius=0.05, track_width=0.3).body_velocity(1.0, float("inf")),
         "wheel_right=inf must be finite"),
        (lambda: nh.DiffDrive(wheel_radius=0.05, track_width=0.3).saturate(0.1, float("-inf")), "omega=-inf must be finite"),
        (lambda: nh.wrap_angle(float("nan")), "angle=NaN must be finite"),
        (lambda: nh.circle((float("nan"), 0.0), radius=1.0, speed=1.0), "centre[0]=NaN must be finite"),
        (lambda: nh.line((0.0, 0.0, float("inf")), length=1.0, speed=1.0), "start[2]=inf must be finite"),
        (lambda: nh.figure_eight((0.0, float("-inf")), size=1.0, period=10.0), "centre[1]=-inf must be finite"),
    ],
)
def test_bad_model_inputs(call, message):
    with pytest.raises(nh.InvalidInputError) as info:
        call()
    assert str(info.value) == message
