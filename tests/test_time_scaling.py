"""Space–time separation from Python: the lecture's rescaling and the uniform law."""

import math

import nonholo as nh
import numpy as np
import pytest


def lecture_plan():
    return nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)


def stretch_oracle(plan, v_max, omega_max, n=40000):
    """Independent duration: ∫ max(1, V/V_max, |ω|/ω_max) dt by the trapezoid rule."""
    t = np.linspace(0, plan.duration, n + 1)
    s = plan.sample(t)
    r = np.maximum.reduce([np.ones_like(t), s.v / v_max, np.abs(s.omega) / omega_max])
    return float(np.sum(0.5 * (r[1:] + r[:-1]) * np.diff(t)))


@pytest.mark.parametrize(
    ("start", "goal", "tf"),
    [
        ((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0),
        ((0, 0, 0, 0), (4, -3, -math.pi / 2, 0), 6.0),
        ((5, 0, -math.pi, 0.5), (0, 0, -math.pi, 0.5), 5.0),
    ],
)
def test_rescaled_reference_respects_bounds_on_the_same_path(start, goal, tf):
    v_max, omega_max = 0.5, 1.0
    plan = nh.plan_flat(start, goal, tf)
    scaled = plan.rescaled(v_max=v_max, omega_max=omega_max)
    s = scaled.sample(np.linspace(0, scaled.duration, 20001))
    assert np.all(np.abs(s.v) <= v_max * (1 + 1e-12))
    assert np.all(np.abs(s.omega) <= omega_max * (1 + 1e-12))
    assert scaled.duration >= plan.length / v_max * (1 - 1e-12)
    assert scaled.duration == pytest.approx(stretch_oracle(plan, v_max, omega_max), rel=1e-4)
    original = plan.sample(np.linspace(0, plan.duration, 20001))
    # Largest distance from the rescaled path to the original (nearest sample).
    pts = np.column_stack([s.x[::20], s.y[::20]])
    ref = np.column_stack([original.x, original.y])
    gaps = np.min(np.linalg.norm(pts[:, None, :] - ref[None, :, :], axis=2), axis=1)
    assert gaps.max() < 1e-3
    np.testing.assert_allclose(scaled.sample(scaled.duration).pose, plan.sample(plan.duration).pose, atol=1e-9)


def test_rescaling_for_a_differential_drive_keeps_its_wheels_within_their_limit():
    """With a drive the lecture's stretch also takes the wheels' ratios |V ± bω/2|/(r·w_max):
    every sample within all three bounds, the wheels' active somewhere, and the duration the
    integral of the largest ratio (computed here from the original samples)."""
    plan = lecture_plan()
    drive = nh.DiffDrive(wheel_radius=0.05, track_width=0.3, wheel_speed_max=9.0)
    scaled = plan.rescaled(v_max=0.5, omega_max=1.0, drive=drive)
    s = scaled.sample(np.linspace(0, scaled.duration, 20001))
    wheels = np.abs(s.v[:, None] + np.array([-1, 1]) * 0.15 * s.omega[:, None]) / 0.05
    assert np.all(np.abs(s.v) <= 0.5 * (1 + 1e-12)) and np.all(np.abs(s.omega) <= 1.0 * (1 + 1e-12))
    assert wheels.max() <= 9.0 * (1 + 1e-12) and wheels.max() >= 9.0 * (1 - 1e-9)
    t = np.linspace(0, plan.duration, 40001)
    o = plan.sample(t)
    rim = np.abs(o.v[:, None] + np.array([-1, 1]) * 0.15 * o.omega[:, None]).max(axis=1) / (0.05 * 9.0)
    r = np.maximum.reduce([np.ones_like(t), o.v / 0.5, np.abs(o.omega) / 1.0, rim])
    assert scaled.duration == pytest.approx(float(np.sum(0.5 * (r[1:] + r[:-1]) * np.diff(t))), rel=1e-4)
    assert scaled.duration > plan.rescaled(v_max=0.5, omega_max=1.0).duration


def test_rescaling_with_loose_bounds_changes_nothing():
    plan = lecture_plan()
    scaled = plan.rescaled(v_max=10.0, omega_max=10.0)
    assert scaled.duration == pytest.approx(15.0, rel=1e-12)
    t = np.linspace(0, scaled.duration, 301)
    np.testing.assert_allclose(scaled.sample(t).as_array(), plan.sample(t).as_array(), atol=1e-9)


def test_uniform_law_has_constant_speed():
    plan = lecture_plan()
    uniform = plan.uniform(30.0)
    s = uniform.sample(np.linspace(0, 30, 601))
    np.testing.assert_allclose(s.v, plan.length / 30.0, rtol=1e-9)
    with pytest.raises(nh.InfeasibleError, match="comes to rest"):
        nh.plan_flat((0, 0, 0, 0), (3, 1, 0, 0.5), 5.0).uniform(10.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(v_max=-1.0, omega_max=1.0), "v_max=-1.0 must be > 0 [m/s]"),
        (dict(v_max=0.0, omega_max=1.0), "v_max=0.0 must be > 0 [m/s]"),
        (dict(v_max=1.0, omega_max=float("nan")), "omega_max=NaN must be > 0 [rad/s]"),
        (dict(v_max=1.0, omega_max=float("inf")), "omega_max=inf must be finite [rad/s]"),
        (dict(v_max=1.0, omega_max=1.0, grid=1), "grid=1 must be >= 2 (intervals)"),
        (dict(v_max=1.0, omega_max=1.0, grid=-5), "grid=-5 must be an integer >= 0"),
        (dict(v_max=1.0, omega_max=1.0, grid=100.5), "grid=100.5 must be an integer >= 0"),
    ],
)
def test_bad_bounds(kwargs, message):
    with pytest.raises(nh.InvalidInputError) as info:
        lecture_plan().rescaled(**kwargs)
    assert str(info.value) == message


@pytest.mark.parametrize("grid", [2, 4, 10, 20, 100])
def test_the_rescaled_clock_agrees_with_the_path_at_any_grid(grid):
    """The clock's integrand has kinks where the active bound switches: tabulated adaptively,
    the duration is the oracle's at every grid, positions do not jump, and the sampled V is the
    speed along the sampled positions."""
    plan = lecture_plan()
    scaled = plan.rescaled(v_max=0.5, omega_max=1.0, grid=grid)
    assert scaled.duration == pytest.approx(stretch_oracle(plan, 0.5, 1.0, n=400000), rel=1e-6)
    t = np.linspace(0, scaled.duration, 200001)
    s = scaled.sample(t)
    step = np.hypot(np.diff(s.x), np.diff(s.y))
    assert step.max() <= 0.5 * (t[1] - t[0]) * (1 + 1e-6), "no jump: never faster than v_max between samples"
    mid_speed = 0.5 * (s.v[1:] + s.v[:-1])
    np.testing.assert_allclose(step / (t[1] - t[0]), mid_speed, rtol=1e-4, atol=1e-6)
