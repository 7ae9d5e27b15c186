"""The figures in docs/figures/: each is there, not blank, of the size its command writes today,
and the figure behind it has the expected panels. `python docs/figures.py` regenerates them."""

import re

import nonholo as nh
import numpy as np
import pytest
from conftest import ROOT
from nonholo.nav import navigate
from nonholo.plot import (
    plot_closed_loop,
    plot_comparison,
    plot_navigation,
    plot_robustness,
    plot_sweep,
    plot_time_scaling,
    plot_tuning,
    plot_value,
)
from nonholo.runner import run_sweep
from nonholo.scenario import default_scenario
from nonholo.suite import ROBOT
from nonholo.sweep import parse_sweep
from nonholo.tune import parse_tuning, tune
from PIL import Image

DOCS = ROOT / "docs" / "figures"
DPI = 110  # what every command saves at


def committed(name):
    with Image.open(DOCS / name) as image:
        return np.asarray(image.convert("RGB"), dtype=float)


def check(name, figure, panels, labels=()):
    """The figure has `panels` axes with these y labels, and the committed PNG its size."""
    axes = [ax for ax in figure.axes if ax.get_visible()]
    assert len(axes) == panels, f"{name}: {len(axes)} panels"
    ylabels = " | ".join(ax.get_ylabel() for ax in axes)
    for label in labels:
        assert re.search(label, ylabels), f"{name}: no panel for {label!r} in {ylabels}"
    image = committed(name)
    width, height = (figure.get_size_inches() * DPI).round().astype(int)
    assert image.shape[:2] == (height, width), f"{name} is not the size its command writes: regenerate it"
    assert image.std() > 20, f"{name} is blank"


@pytest.fixture(scope="module")
def lecture():
    return nh.plan_flat((0, 0, -np.pi / 2, 0.5), (5, 5, -np.pi / 2, 0.5), 15.0)


def test_the_run_figure():
    check("run.png", plot_navigation(navigate(default_scenario())), 3, ["command", "tracking error"])


def test_the_demo_figures(lecture):
    robot = nh.Robot()
    figure = plot_time_scaling({"flat plan": lecture, "lecture rescaling": lecture.rescaled(v_max=0.5, omega_max=1.0)},
                               v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0)
    check("demo.png", figure, 5, ["V", "ω", "a", "ω̇"])
    run = nh.simulate(nh.FlatnessTracker(lecture, robot=robot), reference=lecture)
    check("tracking.png", plot_closed_loop({"flatness": run}, v_max=0.5, omega_max=1.0), 4)


def test_the_comparison_figure(lecture):
    m = nh.simulate(nh.KanayamaTracker(lecture, robot=ROBOT), reference=lecture).metrics
    figure = plot_comparison({("lecture", "kanayama"): m, ("lecture", "lqr"): m}, title="t")
    check("compare.png", figure, 4, ["RMS position error", "largest", "final", "saturated"])


def test_the_sweep_and_tuning_figures(tmp_path):
    text = (ROOT / "examples" / "08_trackers.sweep.toml").read_text().replace("runs = 40", "runs = 2")
    sweep = run_sweep(parse_sweep(text, source="08"), tmp_path, progress=False)
    check("sweep.png", plot_sweep(sweep), 4, ["success rate", "final position error", "RMS tracking error", "time to goal"])
    text = (ROOT / "examples" / "10_tune_flatness.tune.toml").read_text()
    result = tune(parse_tuning(text.replace("trials = 60", "trials = 2").replace("test_seeds = 24", "test_seeds = 2"),
                               source="10"), progress=False)
    check("tune.png", plot_tuning(result), 4, ["training cost", "held-out cost", "held-out RMS", "held-out final"])


def test_the_robustness_figure():
    from nonholo.robustness import robustness

    result = robustness(references={"straight": nh.line((0, 0, 0), length=2.0, speed=0.5)}, lateral=(0.0, 0.5),
                        headings=(0.0, 90.0), noise=((0.0, 0.0), (0.1, 0.3)), seeds=1, park_time=5.0)
    # A basin per tracker, the curves against the noise, the colour bar.
    check("robust.png", plot_robustness(result), len(nh.TRACKERS) + 2, ["lateral offset", "fraction converged"])


def test_the_value_figure():
    grid = nh.StateGrid([-5, -5, -np.pi], [5, 5, np.pi], [31, 31, 16])
    car = nh.Robot(v_max=1, omega_max=1)
    tube = nh.reach_avoid(grid, car, target=(0, 0, 0.5), obstacles=[(2, 0, 0.75)], horizon=1.0, speed=(1, 1))
    time = nh.minimum_time(grid, car, goal=(0, 0, 0.5), obstacles=[(2, 0, 0.75)], speed=(1, 1))
    run = nh.simulate(nh.ValueController(time, robot=car), initial=(-3, 1, 0, 1), duration=3.0)
    figure = plot_value(tube, time, runs=[run], target=[(0, 0, 0.5)], obstacles=[(2, 0, 0.75)])
    # Four θ-slices, the stacked level sets, the minimum time, and the two colour bars.
    check("value.png", figure, 8, ["y \\[m\\]", "reach value", "minimum time"])


def test_the_viewer_screenshot_is_there_and_not_blank():
    image = committed("viewer.png")
    assert image.shape[0] > 800 and image.std() > 20
    assert np.all(np.abs(image - [232, 89, 12]) < 10, axis=-1).sum() > 200, "the driven path and the robot show"
