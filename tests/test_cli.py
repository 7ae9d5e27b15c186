"""The ``nonholo`` command and the numbered examples run, and what they write is right."""

import math
import subprocess
import sys

import matplotlib.image
import nonholo as nh
import numpy as np
import pytest
from conftest import ROOT


def test_demo_writes_figure_csv_and_summary(tmp_path):
    out = tmp_path / "demo"
    run = subprocess.run(
        [sys.executable, "-m", "nonholo.cli", "demo", "--out", str(out)], capture_output=True, text=True, check=True
    )
    assert "lecture rescaling" in run.stdout and "time-optimal to rest" in run.stdout and "end-pose error" in run.stdout
    assert "closed loop (parked" in run.stdout
    tracking = matplotlib.image.imread(out / "tracking.png")
    assert np.std(tracking[..., :3]) > 0.05
    image = matplotlib.image.imread(out / "demo.png")
    assert image.shape[0] > 400 and image.shape[1] > 600
    assert np.std(image[..., :3]) > 0.05, "the figure is not blank"
    data = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True, skip_header=1)
    lecture = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0).rescaled(v_max=0.5, omega_max=1.0)
    assert 0.9 * lecture.duration < data["t"][-1] < 1.1 * lecture.duration
    assert (data["x"][-1], data["y"][-1], data["v"][-1]) == pytest.approx((5.0, 5.0, 0.0), abs=1e-9)
    assert np.all(np.abs(data["v"]) <= 0.5 * 1.01) and np.all(np.abs(data["omega"]) <= 1.0 * 1.01)
    assert np.all(np.abs(data["a"]) <= 0.5 * 1.01)
    assert len(data) == int(np.ceil(data["t"][-1] / 0.01)) + 1


def test_demo_under_absurd_noise_reports_a_wrapped_heading_error(tmp_path):
    # Input noise of 1e100 rad/s (the largest allowed) turns the robot through about 1e98 rad: wrapping
    # that angle once left an "error" of 1e83 rad, which overflowed the figure's log axis.
    run = subprocess.run(
        [sys.executable, "-m", "nonholo.cli", "demo", "--input-noise", "1e100", "1e100", "--out", str(tmp_path)],
        capture_output=True, text=True, check=True,
    )
    closed_loop = next(line for line in run.stdout.splitlines() if line.startswith("closed loop"))
    assert "not parked" in closed_loop
    assert 0.0 <= float(closed_loop.split()[-2]) <= math.pi
    assert (tmp_path / "tracking.png").is_file()


def test_demo_reports_bad_input_and_exits_2(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "nonholo.cli", "demo", "--v-max", "-1", "--out", str(tmp_path)],
        capture_output=True, text=True,
    )
    assert run.returncode == 2
    assert run.stderr.strip() == "nonholo demo: v_max=-1.0 must be > 0 [m/s] (inf for no bound)"


def test_an_output_folder_that_cannot_be_made_is_reported_and_exits_2(tmp_path):
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "out"
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "demo", "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip() == f"nonholo demo: cannot write '{out}': Not a directory"


@pytest.mark.parametrize("example", sorted((ROOT / "examples").glob("[0-9][0-9]_*.py")), ids=lambda p: p.name)
def test_example_runs_and_its_checks_hold(example, tmp_path):
    """Each example asserts what it shows (boundary states, bounds, parking); a failed check fails here."""
    subprocess.run([sys.executable, str(example)], cwd=tmp_path, check=True, capture_output=True, timeout=300)


def test_compare_prints_every_tracker_on_every_reference(tmp_path):
    out = tmp_path / "compare.json"
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "compare", "--json", str(out), "--out", str(tmp_path)],
                         capture_output=True, text=True, check=True)
    from PIL import Image

    with Image.open(tmp_path / "compare.png") as figure:
        image = np.asarray(figure.convert("L"), dtype=float)
    assert image.shape[1] > 1000 and image.std() > 10, "the figure is not blank"
    import json

    table = json.loads(out.read_text())
    rows = table["runs"]
    assert table["units"]["rms_position_error"] == "m" and set(table["units"]) == set(rows[0]) - {"reference", "tracker"}
    assert {r["tracker"] for r in rows} == set(nh.TRACKERS)
    assert len(rows) == len(nh.TRACKERS) * 6
    assert all(r["rms_position_error"] < 0.02 for r in rows), "every tracker within 2 cm RMS under the default noise"
    assert "figure eight" in run.stdout


def test_readme_test_command_is_what_ci_runs():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    marker = "<!-- test-command -->"
    command = readme.split(marker)[1].split("```bash\n")[1].split("```")[0].strip()
    assert command in ci


README_EXAMPLES = [block.split("```")[0] for block in (ROOT / "README.md").read_text().split("```python\n")[1:]]


@pytest.mark.parametrize("code", README_EXAMPLES, ids=[f"example {i + 1}" for i in range(len(README_EXAMPLES))])
def test_readme_python_examples_run(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    if "to_csv" in code:
        assert (tmp_path / "lecture.csv").stat().st_size > 1000


def test_demo_refuses_noise_past_the_largest_setting(tmp_path):
    run = subprocess.run([sys.executable, "-m", "nonholo.cli", "demo", "--input-noise", "1e300", "0", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.strip() == "nonholo demo: input_noise[0]=1e300 must be <= 1e100 [m/s, rad/s]"


def test_run_with_mcap_but_without_rosbags_says_what_to_install_before_the_run(tmp_path, capsys, monkeypatch):
    from nonholo.cli import main

    monkeypatch.setitem(sys.modules, "rosbags", None)  # an import of it fails, as where it is not installed
    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)
    assert main(["run", "--mcap", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == 'nonholo run: writing ROS 2 bags needs rosbags: pip install "nonholo[ros]"'
    assert not (tmp_path / "run.png").exists()  # refused before the run
