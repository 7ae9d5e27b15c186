"""The robustness matrix equals a plain loop of simulate over its cells, with the same seeds,
judged by the convergence rule written out here."""

import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.robustness import robustness, start_off
from nonholo.suite import ROBOT, references


def judged_by_hand(run, tube, settle, lost_distance, tolerance):
    """Converged: within the tube at every tracking period from `settle` on, and parked at the
    end; lost: not parked, or beyond `lost_distance` at a tracking period from `settle` on."""
    tracking = np.array(run.modes) == "track"
    t, error = run.t[: len(tracking)][tracking], run.position_error[: len(tracking)][tracking]
    inside = bool(np.all(error[t >= settle] <= tube))
    parked = run.metrics.final_position_error <= tolerance[0] and run.metrics.final_heading_error <= tolerance[1]
    strayed = bool(np.any(error[t >= settle] > lost_distance))
    return inside and parked, strayed or not parked, math.sqrt(float(np.mean(error**2)))


def test_the_matrix_is_a_loop_of_simulate_over_its_cells_with_the_same_seeds():
    lecture = references()["lecture"]
    settings = dict(tube=0.1, settle=5.0, lost_distance=0.3, tolerance=(0.05, 0.1))
    result = robustness(["kanayama", "pure_pursuit"], references={"lecture": lecture}, lateral=(0.0, 0.5),
                        headings=(0.0, 150.0), noise=((0.0, 0.0), (0.1, 0.3)), seeds=3, **settings)
    assert len(result.cells) == 2 * 2 * 2 * 2 and {c.runs for c in result.cells} == {3}
    for cell in result.cells:
        goal = lecture.sample([lecture.duration])
        verdicts = []
        for seed in range(3):
            switch = nh.TrackThenPark(nh.TRACKERS[cell.tracker](lecture, robot=ROBOT),
                                      nh.PostureRegulator((goal.x[0], goal.y[0], goal.theta[0]), robot=ROBOT),
                                      tolerance=(0.05, 0.1))
            run = nh.simulate(switch, reference=lecture, initial=start_off(lecture, cell.lateral, 0.0, cell.heading),
                              duration=lecture.duration + 20.0, input_noise=cell.noise, seed=seed,
                              stop_at_goal=(0.05, 0.1))
            verdicts.append(judged_by_hand(run, **settings))
        assert cell.converged == pytest.approx(np.mean([v[0] for v in verdicts])), cell
        assert cell.lost == pytest.approx(np.mean([v[1] for v in verdicts])), cell
        assert cell.rms_median == pytest.approx(np.median([v[2] for v in verdicts]), rel=1e-12), cell
    # What the issue measured: from 0.5 m to the side pure pursuit never catches up; Kanayama does.
    assert result.converged("pure_pursuit", lateral=0.5, heading=0.0) == 0.0
    assert result.lost("pure_pursuit", lateral=0.5, heading=0.0) == 1.0
    assert result.converged("kanayama", lateral=0.5, heading=0.0) == 1.0
    assert result.lost("kanayama", lateral=0.5, heading=0.0) == 0.0


def test_a_start_off_the_reference_is_to_its_left_ahead_and_turned():
    line = nh.line((1.0, 2.0, math.pi / 2), length=3.0, speed=0.5)
    assert start_off(line, 0.5, 0.2, 90.0) == pytest.approx((0.5, 2.2, math.pi, 0.0))


def test_bad_robustness_settings_are_named():
    with pytest.raises(nh.InvalidInputError, match="trackers: 'pid' is not a tracker; allowed: flatness"):
        robustness(["pid"])
    with pytest.raises(nh.InvalidInputError, match="seeds=0 must be an integer >= 1"):
        robustness(seeds=0)
    with pytest.raises(nh.InvalidInputError, match="tube=-1 must be a finite number >= 0"):
        robustness(tube=-1)


def test_compare_robust_prints_each_tracker_and_writes_the_figure_and_the_cells(tmp_path, capsys):
    import json

    from nonholo.cli import main

    assert main(["compare", "--robust", "--seeds", "1", "--out", str(tmp_path), "--json", str(tmp_path / "c.json")]) == 0
    printed = capsys.readouterr().out
    assert all(f"\n{kind} " in printed for kind in nh.TRACKERS), printed
    cells = json.loads((tmp_path / "c.json").read_text())["cells"]
    assert len(cells) == len(nh.TRACKERS) * 2 * 28 * 2 and (tmp_path / "robust.png").stat().st_size > 50_000


@pytest.mark.parametrize("kind", sorted(nh.TRACKERS))
def test_no_run_is_lost_at_the_edge_of_a_trackers_stated_envelope(kind):
    from nonholo.robustness import ENVELOPES

    lateral, heading = ENVELOPES[kind]
    result = robustness([kind], lateral=(lateral,), headings=sorted({-heading, 0.0, heading}), noise=((0.1, 0.3),),
                        seeds=200)
    assert sum(c.runs for c in result.cells) >= 400
    assert all(c.lost == 0.0 for c in result.cells), [(c.reference, c.heading, c.lost) for c in result.cells]
    # Beyond the envelope the matrix reports the lost runs for what they are.
    if kind == "pure_pursuit":
        beyond = robustness([kind], lateral=(0.5,), headings=(0.0,), noise=((0.1, 0.3),), seeds=20)
        assert beyond.lost(kind) > 0.4
