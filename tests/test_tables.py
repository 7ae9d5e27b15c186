"""Run tables: a result written as CSV (units line first) or Parquet reads back, with pandas and
numpy, equal to the result's arrays, every column with its unit."""

import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.nav import navigate
from nonholo.scenario import default_scenario
from nonholo.tables import read_csv

ROBOT = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)


@pytest.fixture(scope="module")
def run():
    reference = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)
    return nh.simulate(nh.KanayamaTracker(reference, robot=ROBOT), reference=reference, input_noise=(0.02, 0.05),
                       measurement_noise=(0.01, 0.01, 0.01, 0.01), seed=3)


@pytest.fixture(scope="module")
def navigation():
    return navigate(default_scenario())


def test_a_closed_loop_run_reads_back_equal_from_csv(run, tmp_path):
    pandas = pytest.importorskip("pandas")
    path = run.to_csv(tmp_path / "run.csv")
    table = pandas.read_csv(path, comment="#")
    assert list(table.columns) == list(run.columns())
    assert np.array_equal(table["t"], run.t)
    assert np.array_equal(table[["x", "y", "theta", "v"]].to_numpy(), run.states)
    assert np.array_equal(table[["measured_x", "measured_y", "measured_theta", "measured_v"]].to_numpy(), run.measured)
    assert np.array_equal(table[["command_v", "command_omega"]].to_numpy(), run.commands)
    assert np.array_equal(table[["applied_v", "applied_omega"]].to_numpy(), run.applied)
    assert np.array_equal(table["reference_x"], run.reference.x)
    assert np.array_equal(table["position_error"], run.position_error)
    assert table["saturated"].tolist() == run.saturated.tolist() and tuple(table["mode"]) == run.modes
    units, _ = read_csv(path)
    assert units["theta"] == "rad" and units["command_omega"] == "rad/s" and units["t"] == "s" and units["mode"] == ""
    numbers = np.genfromtxt(path, delimiter=",", names=True, skip_header=1, usecols=range(5))
    assert np.array_equal(numbers["x"], run.states[:, 0])


def test_a_navigation_run_reads_back_equal_from_csv_and_parquet(navigation, tmp_path):
    pandas = pytest.importorskip("pandas")
    table = pandas.read_csv(navigation.to_csv(tmp_path / "nav.csv"), comment="#")
    assert np.array_equal(table[["estimate_x", "estimate_y", "estimate_theta", "estimate_v"]].to_numpy(),
                          navigation.estimates)
    assert np.array_equal(table[["limited_v", "limited_omega"]].to_numpy(), navigation.limited)
    # The reference is NaN where none is tracked: planning, turning, parking.
    tracking = np.array([m == "track" for m in navigation.modes])
    assert np.all(np.isfinite(table["reference_x"][tracking])) and np.all(np.isnan(table["reference_x"][~tracking]))
    errors = np.hypot(navigation.states[tracking, 0] - navigation.reference[tracking, 0],
                      navigation.states[tracking, 1] - navigation.reference[tracking, 1])
    # The core's distance is hypot's within an ulp (nonholo's geometry::norm).
    np.testing.assert_allclose(table["position_error"][tracking], errors, rtol=np.finfo(float).eps, atol=0)
    heading = np.abs(np.angle(np.exp(1j * (navigation.states[tracking, 2] - navigation.reference[tracking, 2]))))
    assert np.allclose(table["heading_error"][tracking], heading, atol=1e-12)
    assert np.all(np.isnan(table["heading_error"][~tracking]))
    assert math.sqrt(np.mean(errors**2)) == pytest.approx(navigation.metrics()["rms_tracking_error"], rel=1e-12)
    assert np.mean(navigation.saturated) == pytest.approx(navigation.metrics()["saturated_fraction"], rel=1e-12)
    pq = pytest.importorskip("pyarrow.parquet")
    parquet = pq.read_table(navigation.to_parquet(tmp_path / "nav.parquet"))
    assert np.array_equal(parquet.column("x").to_numpy(), navigation.states[:, 0])
    assert parquet.column("mode").to_pylist() == list(navigation.modes)
    assert parquet.schema.field("v").metadata == {b"unit": b"m/s"}


def test_a_table_is_never_written_over_a_folder_or_through_a_link(tmp_path):
    run = nh.simulate(nh.PostureRegulator((0.5, 0.0, 0.0)), initial=(0, 0, 0, 0), duration=0.2)
    with pytest.raises(nh.InvalidInputError, match=r"^path='' must name a file of its own$"):
        run.to_csv("")
    (tmp_path / "folder").mkdir()
    (tmp_path / "folder" / "keep.txt").write_text("keep")
    with pytest.raises(nh.InvalidInputError, match="is a folder: give a file's path"):
        run.to_csv(tmp_path / "folder")
    (tmp_path / "target.csv").write_text("keep")
    (tmp_path / "link.csv").symlink_to(tmp_path / "target.csv")
    with pytest.raises(nh.InvalidInputError, match="is a symbolic link: give the file itself"):
        run.to_csv(tmp_path / "link.csv")
    assert (tmp_path / "target.csv").read_text() == "keep" and (tmp_path / "folder" / "keep.txt").read_text() == "keep"
    assert run.to_csv(tmp_path / "run.csv").exists()
