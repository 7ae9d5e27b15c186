"""Many runs at once: a batch equals its runs one by one, to the last bit."""

import dataclasses
import math

import nonholo as nh
import numpy as np
import pytest

ROBOT = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)


@pytest.fixture(scope="module")
def reference():
    return nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0).time_optimal(
        ROBOT.replace(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0)).trajectory


@pytest.mark.parametrize("kind", ["flatness", "kanayama", "mpc"])
def test_a_batch_is_its_runs_one_by_one(reference, kind):
    rng = np.random.default_rng(4)
    n = 6
    s0 = reference.sample(0.0)
    initials = np.column_stack([s0.x[0] + rng.normal(0, 0.1, n), s0.y[0] + rng.normal(0, 0.1, n),
                                s0.theta[0] + rng.normal(0, 0.2, n), np.full(n, 0.5)])
    seeds = [11, 3, 7, 0, 5, 9]
    settings = dict(reference=reference, period=0.02, input_noise=(0.02, 0.05), measurement_noise=(0.01,) * 4,
                    delay=1)
    batch = nh.simulate_many([nh.TRACKERS[kind](reference, robot=ROBOT) for _ in range(n)], initial=initials,
                             seeds=seeds, **settings)
    assert len(batch) == n
    for i, run in enumerate(batch):
        one = nh.simulate(nh.TRACKERS[kind](reference, robot=ROBOT), initial=initials[i], seed=seeds[i], **settings)
        assert np.array_equal(run.states, one.states) and np.array_equal(run.commands, one.commands)
        assert run.metrics == one.metrics
    # The arrays stacked over the runs (n, steps, …).
    for name in nh.BatchRuns.STACKED:
        stacked = getattr(batch, name)
        assert stacked.shape == (n, *np.shape(getattr(batch[0], name))), name
        assert all(np.array_equal(stacked[i], getattr(run, name)) for i, run in enumerate(batch)), name
    # Different seeds give different runs.
    assert not np.array_equal(batch[0].states, batch[1].states)
    metrics = nh.simulate_many([nh.TRACKERS[kind](reference, robot=ROBOT) for _ in range(n)], initial=initials,
                               seeds=seeds, trajectories=False, **settings)
    assert list(metrics) == [run.metrics for run in batch] and len(metrics) == n
    for field in dataclasses.fields(nh.Metrics):
        assert np.array_equal(getattr(metrics, field.name), [getattr(run.metrics, field.name) for run in batch],
                              equal_nan=True), field.name
    assert metrics.stopped_at_goal.dtype == bool and not metrics.stopped_at_goal.any()


def test_one_initial_state_for_all_and_default_seeds(reference):
    runs = nh.simulate_many([nh.KanayamaTracker(reference, robot=ROBOT) for _ in range(3)], reference=reference,
                            input_noise=(0.02, 0.05))
    for seed, run in enumerate(runs):
        one = nh.simulate(nh.KanayamaTracker(reference, robot=ROBOT), reference=reference, input_noise=(0.02, 0.05),
                          seed=seed)
        assert np.array_equal(run.states, one.states)


def test_a_batch_refuses_what_it_cannot_run(reference):
    tracker = nh.KanayamaTracker(reference, robot=ROBOT)
    with pytest.raises(nh.InvalidInputError, match=r"controllers\[1\] is controllers\[0\]: each run needs a"):
        nh.simulate_many([tracker, tracker], reference=reference)
    with pytest.raises(nh.InvalidInputError, match="a controller of your own runs with simulate"):
        nh.simulate_many([object()], reference=reference)
    with pytest.raises(nh.InvalidInputError) as info:
        nh.simulate_many([nh.KanayamaTracker(reference)], initial=np.zeros((2, 4)), reference=reference)
    assert str(info.value) == ("initials has shape (2, 4) and seeds 1 values for 1 controllers: one [x, y, theta, v] "
                               "and one seed each")
    with pytest.raises(nh.InvalidInputError, match=r"initials\[0, 2\]=NaN must be finite"):
        nh.simulate_many([nh.KanayamaTracker(reference)], initial=[[0, 0, math.nan, 0]], reference=reference)


BAD_SETTINGS = [dict(period=-0.02), dict(period=math.nan), dict(period=0.0), dict(duration=-1.0), dict(period=2.0, duration=1.0),
                dict(input_noise=(-1.0, 0.0)), dict(measurement_noise=(0.0, 0.0, math.inf, 0.0)), dict(delay=-1),
                dict(delay=10**6), dict(stop_at_goal=(0.0, 0.1))]


@pytest.mark.parametrize("settings", BAD_SETTINGS, ids=[str(s) for s in BAD_SETTINGS])
@pytest.mark.parametrize("trajectories", [True, False])
def test_a_batch_refuses_exactly_what_simulate_refuses_with_its_message(reference, settings, trajectories):
    """Lanes (Kanayama, flatness) and chunks (LQR) alike: the batch's shared settings go through
    simulate's check, never a panic."""
    with pytest.raises(nh.InvalidInputError) as alone:
        nh.simulate(nh.KanayamaTracker(reference, robot=ROBOT), reference=reference, **settings)
    trackers = [nh.KanayamaTracker(reference, robot=ROBOT), nh.FlatnessTracker(reference, robot=ROBOT),
                nh.LqrTracker(reference, robot=ROBOT)]
    with pytest.raises(nh.InvalidInputError) as batch:
        nh.simulate_many(trackers, reference=reference, trajectories=trajectories, **settings)
    assert str(batch.value) == str(alone.value)


@pytest.mark.parametrize(("seed", "message"), [(-1, "seeds[1]=-1 must be an integer >= 0"),
                                               (2**64, "seeds[1]=18446744073709551616 must be <= 18446744073709551615"),
                                               ("a", "seeds[1]='a' must be an integer >= 0"),
                                               (1.5, "seeds[1]=1.5 must be an integer >= 0")])
def test_a_batch_refuses_a_seed_that_is_not_a_count_by_its_index(reference, seed, message):
    trackers = [nh.KanayamaTracker(reference, robot=ROBOT) for _ in range(2)]
    with pytest.raises(nh.InvalidInputError) as info:
        nh.simulate_many(trackers, reference=reference, seeds=[0, seed], trajectories=False)
    assert str(info.value) == message


def test_runs_that_stop_at_the_goal_are_stacked_with_nan_past_their_end():
    goal = (2.0, 1.0, 0.5)
    initials = [(1.5, 1.0, 0.5, 0.0), (0.0, 0.0, 0.0, 0.0)]
    batch = nh.simulate_many([nh.PostureRegulator(goal, robot=ROBOT) for _ in initials], initial=initials, goal=goal,
                             duration=60.0, stop_at_goal=(0.02, 0.05))
    lengths = [len(run.t) for run in batch]
    assert all(run.stopped_at_goal for run in batch) and lengths[0] != lengths[1], lengths
    states = batch.states
    assert states.shape == (2, max(lengths), 4)
    for i, run in enumerate(batch):
        assert np.array_equal(states[i, :lengths[i]], run.states) and np.isnan(states[i, lengths[i]:]).all()
    with pytest.raises(AttributeError, match="no stacked array 'modes'"):
        _ = batch.modes


def test_a_batch_that_would_record_more_than_a_run_may_is_refused_before_it_allocates():
    """Recorded, a batch holds at most 10⁷ periods over all its runs, as one run may: 2000 runs of
    10⁴ periods and 4 of 10⁷ are refused by name (they aborted the process); without the record
    the same batch runs."""
    regulators = [nh.PostureRegulator((1.0, 0.0, 0.0)) for _ in range(2000)]
    with pytest.raises(nh.InvalidInputError) as info:
        nh.simulate_many(regulators, initial=(0, 0, 0, 0), period=0.01, duration=100.0)
    assert str(info.value) == ("runs=2000 must be <= 999 at 10001 periods each when their steps are recorded (at most "
                               "10000000 in all, as one run); without the record (the metrics alone) any number")
    with pytest.raises(nh.InvalidInputError, match=r"^runs=4 must be <= 0 at 10000001 periods"):
        nh.simulate_many(regulators[:4], initial=(0, 0, 0, 0), period=0.01, duration=1e5)
    batch = nh.simulate_many(regulators[:20], initial=(0, 0, 0, 0), period=0.01, duration=100.0, trajectories=False)
    assert len(batch.final_position_error) == 20
