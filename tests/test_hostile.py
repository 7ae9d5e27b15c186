"""Hostile input (issue 16): what once crashed, hung or returned NaN now gives a result or a
typed error naming the parameter."""

import math

import nonholo as nh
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
