"""Gain tuning: the tuned gains beat the defaults on held-out seeds, the reported costs are those
of plain runs, and the written TOML is scenario-ready."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import nonholo as nh
import numpy as np
import pytest
from nonholo.scenario import parse_scenario
from nonholo.suite import references
from nonholo.tune import HELD_OUT, parse_tuning, scenario_gains, search_space, tune

pytest.importorskip("optuna")
ROOT = Path(__file__).resolve().parents[1]
ROBOT = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
SLOW = {"kpx": 0.1, "kdx": 0.6, "kpy": 0.1, "kdy": 0.6}
SLOW_PARK = {"k1": 0.15, "k2": 0.4, "k3": 0.15}
"""The case's own gains, deliberately slow: the defaults that the tuning must beat."""
TUNING = """
[case]
reference = "lecture"
park_time = 15.0
tolerance = [0.02, 0.05]
robot = { v_max = 1.0, omega_max = 2.0, a_max = 1.0, omega_dot_max = 4.0 }
noise = { input = [0.1, 0.3] }
controller = { kind = "flatness", kpx = 0.1, kdx = 0.6, kpy = 0.1, kdy = 0.6 }
park = { k1 = 0.15, k2 = 0.4, k3 = 0.15 }
[tune]
gains = ["controller", "park"]
offsets = [[0.0, 0.0, 0.0], [0.3, -0.2, 0.5]]
train_seeds = 4
test_seeds = 12
trials = 16
[tune.cost]
rms_tracking_error = 1.0
final_position_error = 10.0
failure = 1.0
"""


def plain_cost(controller_gains, park_gains, seeds, offsets):
    """The held-out cost, one simulate() call per run, from the cost's stated weights."""
    reference = references()["lecture"]
    start, end = reference.sample(0.0), reference.sample(reference.duration)
    goal = (end.x[0], end.y[0], end.theta[0])
    costs = []
    for dx, dy, dtheta in offsets:
        for seed in seeds:
            switch = nh.TrackThenPark(nh.FlatnessTracker(reference, robot=ROBOT, **controller_gains),
                                      nh.PostureRegulator(goal, robot=ROBOT, **park_gains), tolerance=(0.02, 0.05))
            m = nh.simulate(switch, initial=(start.x[0] + dx, start.y[0] + dy, start.theta[0] + dtheta, start.v[0]),
                            reference=reference, duration=reference.duration + 15.0, input_noise=(0.1, 0.3), seed=seed,
                            stop_at_goal=(0.02, 0.05)).metrics
            parked = m.final_position_error <= 0.02 and m.final_heading_error <= 0.05
            costs.append(m.rms_position_error + 10.0 * m.final_position_error + (0.0 if parked else 1.0))
    return float(np.mean(costs))


@pytest.fixture(scope="module")
def tuned():
    return tune(parse_tuning(TUNING, source="tune.toml"), progress=False)


def test_the_tuned_gains_beat_the_defaults_on_held_out_seeds(tuned):
    assert len(tuned.trial_costs) == 16
    assert tuned.tuned_cost < 0.8 * tuned.default_cost
    assert len(tuned.default_outcomes) == len(tuned.tuned_outcomes) == 2 * 12


def test_the_held_out_costs_are_those_of_plain_runs(tuned):
    seeds, offsets = range(HELD_OUT, HELD_OUT + 12), [(0.0, 0.0, 0.0), (0.3, -0.2, 0.5)]
    assert tuned.default_cost == pytest.approx(plain_cost(SLOW, SLOW_PARK, seeds, offsets), rel=1e-12)
    controller = {k: v for k, v in tuned.gains["controller"].items() if k != "kind"}
    assert tuned.tuned_cost == pytest.approx(plain_cost(controller, tuned.gains["park"], seeds, offsets), rel=1e-12)


def test_the_written_gains_are_scenario_ready(tuned):
    tables = tomllib.loads(tuned.toml())
    assert tables["controller"] == tuned.gains["controller"] and tables["controller"]["kind"] == "flatness"
    scenario = parse_scenario(
        'map = "office"\nstart = [1.0, 1.0, 0.0]\ngoal = [14.0, 8.0, 0.0]\n' + tuned.toml(), source="tuned.toml")
    assert scenario.controller == "flatness"
    assert scenario.gains == {k: v for k, v in tuned.gains["controller"].items() if k != "kind"}
    assert scenario.park == tuned.gains["park"]


def test_the_search_space_is_the_cores_fields_and_its_trials_become_scenario_tables():
    """Each searched field (each component of a list) is a parameter with the core's range;
    a trial's parameters become the scenario's [controller] and [park] tables, lists in order."""
    space = search_space("mpc", ["controller", "park"])
    assert list(space) == ["controller.horizon", "controller.q[0]", "controller.q[1]", "controller.q[2]",
                           "controller.r[0]", "controller.r[1]", "park.k1", "park.k2", "park.k3"]
    q = next(f for f in nh._core.TRACKERS["mpc"].fields if f.name == "q")
    assert space["controller.q[2]"] == (space["controller.q[2]"][0], q.search[2]) and q.search[2][2]
    assert search_space("kanayama", ["park"]).keys() == {"park.k1", "park.k2", "park.k3"}
    params = {"controller.r[1]": 5.0, "controller.horizon": 12, "controller.q[0]": 1.0, "controller.q[1]": 2.0,
              "controller.q[2]": 3.0, "controller.r[0]": 4.0, "park.k1": 1.0}
    gains = scenario_gains("mpc", params)
    assert gains == {"controller": {"kind": "mpc", "horizon": 12, "q": [1.0, 2.0, 3.0], "r": [4.0, 5.0]},
                     "park": {"k1": 1.0}}


def test_the_cli_writes_the_tuned_toml_and_its_figure(tmp_path):
    (tmp_path / "t.toml").write_text(TUNING.replace("trials = 16", "trials = 4").replace("test_seeds = 12",
                                                                                         "test_seeds = 4"))
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "tune", str(tmp_path / "t.toml"), "--out",
                          str(tmp_path / "out"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "defaults" in run.stdout and "tuned" in run.stdout
    assert tomllib.loads((tmp_path / "out" / "tuned.toml").read_text())["park"].keys() == {"k1", "k2", "k3"}
    from PIL import Image

    image = np.asarray(Image.open(tmp_path / "out" / "tune.png").convert("L"), dtype=float)
    assert image.std() > 10


@pytest.mark.parametrize("change, message", [
    (("gains = [\"controller\", \"park\"]", "gains = [\"wheels\"]"), "tune.gains=['wheels'] must list"),
    (("trials = 16", "trials = 0"), "tune.trials=0 must be an integer in [1, 100000]"),
    (("failure = 1.0", "failure = -1.0"), "tune.cost.failure=-1.0 must be a weight in [0, 1e+100]"),
    (("failure = 1.0", "failures = 1.0"), "unknown field 'tune.cost.failures'"),
    (("offsets = [[0.0, 0.0, 0.0], [0.3, -0.2, 0.5]]", "offsets = [[0.0, 0.0]]"), "tune.offsets[0]=[0.0, 0.0] must be"),
    (("reference = \"lecture\"", "reference = \"nowhere\""), "reference='nowhere' must be one of"),
])
def test_a_bad_tuning_is_refused_naming_the_field(change, message):
    with pytest.raises(nh.InvalidInputError, match=re.escape(message)):
        parse_tuning(TUNING.replace(*change), source="t.toml")


def test_the_example_tuning_parses_and_tunes(tmp_path):
    example = ROOT / "examples" / "10_tune_flatness.tune.toml"
    text = example.read_text().replace("trials = 60", "trials = 3").replace("test_seeds = 24", "test_seeds = 2")
    result = tune(parse_tuning(text, source=example.name), progress=False)
    assert result.gains["controller"]["kind"] == "flatness" and len(result.trial_costs) == 3
