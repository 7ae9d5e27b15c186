"""Monte Carlo sweeps: the statistics equal a plain loop over the same seeds, the intervals their
closed forms, the CLI writes its tables and figure, an interrupted sweep resumes to the same
numbers, and Ray gives the numbers of the local run."""

import dataclasses
import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import nonholo as nh
import numpy as np
import pytest
from nonholo.nav import navigate
from nonholo.runner import run_sweep
from nonholo.scenario import default_scenario
from nonholo.stats import bootstrap_interval, wilson_interval
from nonholo.suite import references
from nonholo.sweep import parse_sweep
from nonholo.tables import has_parquet, read_csv

ROOT = Path(__file__).resolve().parents[1]
ROBOT = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
TRACKING = """
runs = 12
first_seed = 5
[case]
reference = "lecture"
offset = [0.2, -0.15, 0.4]
park_time = 15.0
tolerance = [0.015, 0.05]
[case.robot]
v_max = 1.0
omega_max = 2.0
a_max = 1.0
omega_dot_max = 4.0
[case.noise]
measurement = [0.005, 0.005, 0.01, 0.01]
[vary]
"controller.kind" = ["flatness", "kanayama"]
"noise.input" = [[0.02, 0.05], [0.2, 0.6]]
"""


def plain_loop(kind, input_noise, seeds):
    """The runs of one setting, one simulate() call per seed, built here from the case's words."""
    reference = references()["lecture"]
    start, end = reference.sample(0.0), reference.sample(reference.duration)
    goal = (end.x[0], end.y[0], end.theta[0])
    initial = (start.x[0] + 0.2, start.y[0] - 0.15, start.theta[0] + 0.4, start.v[0])
    out = []
    for seed in seeds:
        controller = nh.TrackThenPark(nh.TRACKERS[kind](reference, robot=ROBOT), nh.PostureRegulator(goal, robot=ROBOT),
                                      tolerance=(0.015, 0.05))
        run = nh.simulate(controller, initial=initial, reference=reference, duration=reference.duration + 15.0,
                          input_noise=input_noise, measurement_noise=(0.005, 0.005, 0.01, 0.01), seed=seed,
                          stop_at_goal=(0.015, 0.05))
        out.append(run.metrics)
    return out


@pytest.fixture(scope="module")
def tracking_sweep(tmp_path_factory):
    sweep = parse_sweep(TRACKING, source="tracking.toml")
    return run_sweep(sweep, tmp_path_factory.mktemp("sweep"), progress=False)


def test_the_statistics_are_those_of_a_plain_loop_over_the_same_seeds(tracking_sweep):
    result = tracking_sweep
    assert [row["setting"] for row in result.summary] == [0, 1, 2, 3]
    for i, setting in enumerate(result.sweep.settings()):
        metrics = plain_loop(setting["controller.kind"], tuple(setting["noise.input"]), range(5, 17))
        runs = [r for r in result.runs if r["setting"] == i]
        assert [r["seed"] for r in runs] == list(range(5, 17))
        for run, m in zip(runs, metrics, strict=True):
            assert run["final_position_error"] == m.final_position_error
            assert run["rms_tracking_error"] == m.rms_position_error
        success = [m.final_position_error <= 0.015 and m.final_heading_error <= 0.05 for m in metrics]
        final = [m.final_position_error for m in metrics]
        row = result.summary[i]
        assert row["runs"] == 12 and row["success_rate"] == sum(success) / 12
        assert (row["success_low"], row["success_high"]) == wilson_interval(sum(success), 12)
        assert row["final_position_error_p50"] == pytest.approx(np.median(final), abs=1e-15)
        assert row["final_position_error_p95"] == pytest.approx(np.percentile(final, 95), abs=1e-15)
        assert row["rms_tracking_error_mean"] == pytest.approx(np.mean([m.rms_position_error for m in metrics]), rel=1e-14)
        assert row["control_effort_mean"] == pytest.approx(np.mean([m.control_effort for m in metrics]), rel=1e-14)
        times = [m.time_to_goal for m, ok in zip(metrics, success, strict=True) if ok]
        assert row["time_to_goal_p50"] == pytest.approx(np.median(times), abs=1e-12) if times else math.isnan(
            row["time_to_goal_p50"])
        for key in ("final_position_error_p50", "rms_tracking_error_mean"):
            assert row[f"{key}_low"] <= row[key] <= row[f"{key}_high"]
    # The case is hard enough that the settings differ: heavy noise fails some runs.
    rates = [row["success_rate"] for row in result.summary]
    assert min(rates) < max(rates)


def test_wilson_interval_solves_its_defining_quadratic():
    """The Wilson interval's ends are the p with |p̂ − p| = z·sqrt(p(1 − p)/n): the roots of
    (1 + z²/n)p² − (2p̂ + z²/n)p + p̂² = 0."""
    z = 1.959963984540054
    for k, n in [(0, 10), (3, 10), (10, 10), (37, 40), (1, 1), (500, 1000)]:
        p = k / n
        a, b, c = 1 + z * z / n, -(2 * p + z * z / n), p * p
        roots = sorted(np.roots([a, b, c]).real)
        low, high = wilson_interval(k, n)
        assert low == pytest.approx(roots[0], abs=1e-12) and high == pytest.approx(roots[1], abs=1e-12)
    assert wilson_interval(0, 12)[0] == 0.0 and wilson_interval(12, 12)[1] == 1.0


def test_bootstrap_intervals_are_seeded_and_bracket_the_statistic():
    rng = np.random.default_rng(3)
    values = rng.lognormal(size=200)
    first = bootstrap_interval(values, lambda v: np.median(v, axis=-1))
    assert first == bootstrap_interval(values, lambda v: np.median(v, axis=-1))
    assert first[0] < np.median(values) < first[1]
    # The mean's interval is about ±1.96 standard errors.
    low, high = bootstrap_interval(values, lambda v: np.mean(v, axis=-1))
    error = values.std(ddof=1) / math.sqrt(len(values))
    assert (high - low) / (2 * 1.96 * error) == pytest.approx(1.0, abs=0.15)
    assert bootstrap_interval(np.full(9, 2.5), lambda v: np.mean(v, axis=-1)) == (2.5, 2.5)


def test_the_cli_writes_its_tables_and_figure_and_they_read_back(tmp_path):
    (tmp_path / "s.toml").write_text(TRACKING)
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "sweep", str(tmp_path / "s.toml"), "--out",
                          str(tmp_path / "out"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert 'controller.kind = "kanayama", noise.input = [0.2, 0.6]' in run.stdout
    units, rows = read_csv(tmp_path / "out" / "runs.csv")
    assert units["final_position_error"] == "m" and units["time_to_goal"] == "s" and len(rows) == 48
    pandas = pytest.importorskip("pandas")
    table = pandas.read_csv(tmp_path / "out" / "runs.csv", comment="#")
    expected = run_sweep(parse_sweep(TRACKING, source="s.toml"), tmp_path / "again", progress=False)
    assert table["final_position_error"].tolist() == [r["final_position_error"] for r in expected.runs]
    assert sorted(set(table["noise.input"])) == ["[0.02, 0.05]", "[0.2, 0.6]"]
    _, summary = read_csv(tmp_path / "out" / "summary.csv")
    assert [float(r["success_rate"]) for r in summary] == [r["success_rate"] for r in expected.summary]
    from PIL import Image

    image = np.asarray(Image.open(tmp_path / "out" / "sweep.png").convert("L"), dtype=float)
    assert image.shape[1] > 1000 and image.std() > 10, "the figure is not blank"
    if has_parquet():
        import pyarrow.parquet as pq

        parquet = pq.read_table(tmp_path / "out" / "runs.parquet")
        assert parquet.column("final_position_error").to_pylist() == [r["final_position_error"] for r in expected.runs]
        assert parquet.schema.field("final_position_error").metadata == {b"unit": b"m"}


NAVIGATION = """
runs = {runs}
[case]
scenario = "default"
max_time = 90.0
[vary]
"noise.input" = [[0.02, 0.05], [0.05, 0.1]]
"""


def test_an_interrupted_sweep_keeps_its_runs_and_resumes_to_the_same_numbers(tmp_path):
    (tmp_path / "nav.toml").write_text(NAVIGATION.format(runs=150))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "nonholo.cli", "sweep", str(tmp_path / "nav.toml"), "--out", str(out), "--quiet"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    table = out / "runs.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not table.exists() or len(table.read_text().splitlines()) < 12):
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    kept = len(read_csv(table)[1])
    assert 10 <= kept < 300
    assert f"interrupted with {kept} of 300 runs finished, kept in {table}" in stderr
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    whole = run_sweep(parse_sweep(NAVIGATION.format(runs=150), source="nav.toml"), tmp_path / "whole", progress=False)
    _, rows = read_csv(table)
    assert len(rows) == 300
    by_key = {(int(r["setting"]), int(r["seed"])): r for r in rows}
    for run in whole.runs:
        row = by_key[(run["setting"], run["seed"])]
        assert float(row["final_position_error"]) == run["final_position_error"]
        assert float(row["control_effort"]) == run["control_effort"]
    _, summary = read_csv(out / "summary.csv")
    assert [float(r["final_position_error_p95"]) for r in summary] == [r["final_position_error_p95"] for r in whole.summary]


def test_a_navigation_sweep_runs_the_whole_navigator_per_run(tmp_path):
    result = run_sweep(parse_sweep(NAVIGATION.format(runs=3), source="nav.toml"), tmp_path, progress=False)
    scenario = default_scenario()

    for run in result.runs:
        noise = tuple(result.sweep.settings()[run["setting"]]["noise.input"])
        one = navigate(dataclasses.replace(scenario, seed=run["seed"], max_time=90.0, input_noise=noise)).metrics()
        assert run["success"] == (one["status"] == "done")
        assert run["final_position_error"] == one["final_position_error"]
        assert run["rms_tracking_error"] == one["rms_tracking_error"]


def test_a_table_of_another_sweep_is_not_resumed(tmp_path):
    run_sweep(parse_sweep(TRACKING.replace("runs = 12", "runs = 2"), source="a.toml"), tmp_path, progress=False)
    other = parse_sweep(TRACKING.replace("runs = 12", "runs = 2").replace("[0.2, 0.6]", "[0.3, 0.6]"), source="b.toml")
    with pytest.raises(nh.InvalidInputError, match="holds setting 1, seed 5, which this sweep does not have"):
        run_sweep(other, tmp_path, progress=False)


@pytest.mark.parametrize("text, message", [
    ("runs = 0\n[case]\nreference = 'lecture'", "runs=0 must be an integer in [1, 10000000]"),
    ("runs = 2\n[case]\nreference = 'eight'", "reference='eight' must be one of the suite's references"),
    ("runs = 2\n[case]\nreference = 'lecture'\n[vary]\nseed = [1, 2]", "'seed' is not a field of the case"),
    ("runs = 2\n[case]\nreference = 'lecture'\n[vary]\nwheels = [1]", "'wheels' is not a field of the case"),
    ("runs = 2\n[case]\nreference = 'lecture'\n[vary]\n'noise.input' = []", "must be a non-empty list"),
    ("runs = 2\n[case]\nreference = 'lecture'\n[case.controller]\nkind = 'kanayama'\n[vary]\n'controller.kx' = [1.0, -1.0]",
     "s.toml (setting 1: controller.kx = -1.0): controller.kx=-1.0 must be"),
    ("runs = 2\n[case]\nreference = 'lecture'\n[case.controller]\nkind = 'flatness'\nkx = 1.0",
     "controller.kx is not a setting of 'flatness'"),
    ("runs = 2\n[case]\nscenario = 'missing.toml'", "scenario file 'missing.toml' does not exist"),
    ("runs = 2\n[case]\nscenario = 'default'\n[vary]\n'robot.v_max' = [0.5, -1.0]", "robot.v_max=-1"),
    ("runs = 2\n[case]\nreference = 'lecture'\nnoise = { input = [0.1, 0.1] }\n[vary]\n'noise.input.x' = [1]",
     "s.toml (setting 0: noise.input.x = 1): 'noise.input' is not a table, so 'noise.input.x' cannot be varied"),
    ("runs = 2\n[case]\nreference = 'lecture'\n[vary]\noffset = [[1e300, 0, 0]]",
     "offset=[1e+300, 0.0, 0.0] must be within ±1e+100 [m, m, rad]"),
    ("runs = 1000000\n[case]\nreference = 'lecture'\n[vary]\ndelay = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10]",
     "11 settings × runs=1000000 is 1.1e+07 runs; at most 1e+07"),
])
def test_a_bad_sweep_is_refused_before_any_run_naming_the_field(text, message):
    with pytest.raises(nh.InvalidInputError, match=re.escape(message)):
        parse_sweep(text, source="s.toml")


def test_a_value_the_runs_would_refuse_is_named_with_its_setting_before_any_run():
    """The core's check of a run's settings, through a batch of none, before the first run."""
    with pytest.raises(nh.InvalidInputError, match=re.escape("s.toml (setting 1: park_time = 1e+300): period=0.02 must be")):
        parse_sweep("runs = 1\n[case]\nreference = 'lecture'\n[vary]\npark_time = [1.0, 1e300]", source="s.toml")


def test_ray_gives_the_numbers_of_the_local_run(tmp_path, monkeypatch):
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")  # a local test instance; read when Ray is imported
    ray = pytest.importorskip("ray")
    sweep = parse_sweep(TRACKING.replace("runs = 12", "runs = 70"), source="s.toml")
    local = run_sweep(sweep, tmp_path / "local", progress=False)
    try:
        on_ray = run_sweep(sweep, tmp_path / "ray", ray_address="local", progress=False)
    finally:
        ray.shutdown()
    same = json.dumps  # NaN (a failed run's time to goal) equals itself as text
    assert same(on_ray.runs) == same(local.runs) and same(on_ray.summary) == same(local.summary)


@pytest.mark.parametrize("example", sorted((ROOT / "examples").glob("*.sweep.toml")), ids=lambda p: p.name)
def test_the_example_sweeps_run(example, tmp_path):
    """Each example sweep, at two runs per setting (the examples' own counts are for the figures)."""
    text = re.sub(r"(?m)^runs = \d+", "runs = 2", example.read_text())
    result = run_sweep(parse_sweep(text, source=example.name, folder=example.parent), tmp_path, progress=False)
    assert len(result.runs) == 2 * len(result.sweep.settings())
    assert all(row["success_rate"] >= 0.5 for row in result.summary[:1]), "the gentlest setting parks"
