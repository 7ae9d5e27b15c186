//! A batch of closed-loop runs equals its runs one by one, to the last bit, whatever mix of
//! controllers it holds: trackers of the batch's reference (which the batch samples once per
//! period for a chunk of runs), trackers of another copy of it (which sample it themselves), a
//! posture regulator, and runs that fail, over several chunks.

use std::sync::Arc;

use nonholo::control::*;
use nonholo::flat::{self, FlatOptions};
use nonholo::sim::batch::LANES;
use nonholo::sim::{closed_loop, closed_loop_many, ClosedLoopOptions, Noise, Run};
use nonholo::{PathTrajectory, Pose, Robot, Trajectory};
use rand::{rngs::StdRng, Rng, SeedableRng};

fn lecture() -> PathTrajectory {
    PathTrajectory::from_flat(
        flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap(),
    )
}

/// The Python suite's robot.
fn robot() -> Robot {
    Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, ..Robot::default() }
}

/// The i-th controller of the mix; `reference` is the batch's, `copy` an equal reference at
/// another address.
fn controller(i: usize, reference: &Arc<dyn Trajectory>, copy: &Arc<dyn Trajectory>) -> Box<dyn Controller> {
    match i % 6 {
        0 => Box::new(KanayamaTracker::new(reference.clone(), KanayamaGains::default(), robot()).unwrap()),
        1 => Box::new(FlatnessTracker::new(reference.clone(), FlatnessGains::default(), robot()).unwrap()),
        2 => Box::new(LqrTracker::new(reference.clone(), LqrWeights::default(), robot()).unwrap()),
        3 => Box::new(PurePursuit::new(reference.clone(), PursuitSettings::default(), robot()).unwrap()),
        4 => Box::new(
            KanayamaTracker::new(copy.clone(), KanayamaGains { kx: 2.0, ..Default::default() }, robot()).unwrap(),
        ),
        _ => Box::new(PostureRegulator::new(Pose::new(5.0, 5.0, 0.3), AicardiGains::default(), robot()).unwrap()),
    }
}

#[test]
fn a_mixed_batch_over_several_chunks_is_its_runs_one_by_one() {
    let reference: Arc<dyn Trajectory> = Arc::new(lecture());
    let copy: Arc<dyn Trajectory> = Arc::new(lecture());
    let n = 2 * LANES + 7;
    let mut rng = StdRng::seed_from_u64(19);
    let s0 = reference.sample(0.0);
    let initials: Vec<[f64; 4]> = (0..n)
        .map(|i| {
            let start = [s0.x + rng.random_range(-0.2..0.2), s0.y + rng.random_range(-0.2..0.2), s0.theta, 0.3];
            // Two runs fail at once: a start that is not finite.
            if i == 5 || i == LANES + 1 {
                [f64::NAN, 0.0, 0.0, 0.0]
            } else {
                start
            }
        })
        .collect();
    let noise = Noise { input: [0.02, 0.05], measurement: [0.01, 0.01, 0.02, 0.01] };
    for record in [true, false] {
        let options = ClosedLoopOptions {
            duration: 8.0,
            noise,
            delay: 1,
            stop_at_goal: Some([0.05, 0.05]),
            record,
            ..Default::default()
        };
        let mut controllers: Vec<Box<dyn Controller>> = (0..n).map(|i| controller(i, &reference, &copy)).collect();
        let mut runs: Vec<Run<'_>> = controllers
            .iter_mut()
            .zip(&initials)
            .enumerate()
            .map(|(i, (c, &initial))| Run { controller: c.as_mut(), initial, seed: 1000 + i as u64 })
            .collect();
        let goal = Some(Pose::new(5.0, 5.0, 0.3));
        let batch = closed_loop_many(&mut runs, Some(reference.as_ref()), goal, &options).unwrap();
        assert_eq!(batch.len(), n);
        for (i, outcome) in batch.iter().enumerate() {
            let mut one = controller(i, &reference, &copy);
            let options = ClosedLoopOptions { seed: 1000 + i as u64, ..options };
            let single = closed_loop(one.as_mut(), initials[i], Some(reference.as_ref()), goal, &options);
            match (outcome, single) {
                (Ok(run), Ok(single)) => {
                    assert_eq!(run.steps, single.steps, "run {i}");
                    assert_eq!(run.tracked, single.tracked, "run {i}");
                    // Debug prints each float exactly (and NaN, which is not equal to itself).
                    assert_eq!(format!("{:?}", run.metrics), format!("{:?}", single.metrics), "run {i}");
                }
                (Err(error), Err(single)) => assert_eq!(error.to_string(), single.to_string(), "run {i}"),
                (outcome, single) => panic!("run {i}: batch {:?}, single {:?}", outcome.is_ok(), single.is_ok()),
            }
        }
        assert!(batch[5].as_ref().is_err_and(|e| e.to_string().contains("initial")));
    }
}

#[test]
fn a_tracker_given_its_reference_sample_commands_as_it_does_alone() {
    let reference: Arc<dyn Trajectory> = Arc::new(lecture());
    let mut rng = StdRng::seed_from_u64(7);
    for i in 0..3 {
        let (mut given, mut alone) = (controller(i, &reference, &reference), controller(i, &reference, &reference));
        assert!(given.sampled().is_some_and(|r| Arc::ptr_eq(r, &reference)));
        for k in 0..2000 {
            let t = 0.01 * k as f64 + rng.random_range(0.0..0.005);
            let state = [rng.random_range(-1.0..6.0), rng.random_range(-1.0..6.0), rng.random_range(-3.0..3.0), 0.4];
            let sample = reference_at(reference.as_ref(), t);
            assert_eq!(given.command_at(t, &sample, &state), alone.command(t, &state), "controller {i} at t={t}");
        }
    }
    let park = controller(5, &reference, &reference);
    assert!(park.sampled().is_none(), "the posture regulator tracks no reference");
}

/// Runs in lanes (Kanayama's law and the flatness tracker's, mixed, on the batch's reference and
/// one robot, metrics only) are their runs alone to the bit, over partial groups and every
/// stage's rare branch: input and measurement noise, a delay, rate limits, a differential drive
/// whose wheels bind, stopping at the goal, a start that is not finite, a heading beyond a
/// million radians (libm's sincos), a start faster than the robot's bound, and a start 1e250 m
/// away (the saturation's normalized quotients, the distance's hypot).
#[test]
fn runs_in_lanes_are_their_runs_alone() {
    use nonholo::model::DiffDrive;
    let reference: Arc<dyn Trajectory> = Arc::new(lecture());
    let drive = DiffDrive::new(0.05, 0.3, 16.0).unwrap();
    let mut rng = StdRng::seed_from_u64(23);
    let s0 = reference.sample(0.0);
    for robot in [robot(), Robot { drive: Some(drive), ..robot() }] {
        let n = 3 * nonholo::sim::lanes::WIDTH + 5;
        let initials: Vec<[f64; 4]> = (0..n)
            .map(|i| match i {
                3 => [f64::NAN, 0.0, 0.0, 0.0],
                9 => [s0.x, s0.y, 3.2e6, 0.2],
                14 => [1e250, -1e250, s0.theta, 0.0],
                // Faster than the robot's bound: the rates give way to it (a group of commands
                // within the bounds whose limits are not).
                20 => [s0.x, s0.y, s0.theta, 1.5],
                _ => [s0.x + rng.random_range(-0.3..0.3), s0.y + rng.random_range(-0.3..0.3), s0.theta, 0.3],
            })
            .collect();
        let noise = Noise { input: [0.02, 0.05], measurement: [0.01, 0.01, 0.02, 0.01] };
        let goal = Pose::new(flat::LECTURE_GOAL.x, flat::LECTURE_GOAL.y, 0.0);
        for options in [
            ClosedLoopOptions { duration: 12.0, noise, delay: 2, record: false, ..Default::default() },
            ClosedLoopOptions { duration: 30.0, stop_at_goal: Some([0.3, 3.0]), record: false, ..Default::default() },
        ] {
            // Every third run the flatness tracker's, the others Kanayama's, each with gains of its own.
            let controller = |i: usize| -> Box<dyn Controller> {
                let f = 0.1 * i as f64;
                if i % 3 == 0 {
                    let gains = FlatnessGains { kpx: 1.0 + f, kdx: 2.0, kpy: 1.0, kdy: 2.0 - 0.02 * i as f64 };
                    Box::new(FlatnessTracker::new(reference.clone(), gains, robot).unwrap())
                } else {
                    let gains = KanayamaGains { kx: 0.5 + f, ..Default::default() };
                    Box::new(KanayamaTracker::new(reference.clone(), gains, robot).unwrap())
                }
            };
            let mut controllers: Vec<Box<dyn Controller>> = (0..n).map(controller).collect();
            let mut runs: Vec<Run<'_>> = controllers
                .iter_mut()
                .zip(&initials)
                .enumerate()
                .map(|(i, (c, &initial))| Run { controller: c.as_mut(), initial, seed: 77 * i as u64 })
                .collect();
            let batch = closed_loop_many(&mut runs, Some(reference.as_ref()), Some(goal), &options).unwrap();
            let mut stopped = 0;
            for (i, outcome) in batch.iter().enumerate() {
                let mut one = controller(i);
                let options = ClosedLoopOptions { seed: 77 * i as u64, ..options };
                let single = closed_loop(one.as_mut(), initials[i], Some(reference.as_ref()), Some(goal), &options);
                match (outcome, single) {
                    (Ok(run), Ok(single)) => {
                        assert_eq!(format!("{:?}", run.metrics), format!("{:?}", single.metrics), "run {i}");
                        assert_eq!(run.stopped_at_goal, single.stopped_at_goal, "run {i}");
                        stopped += usize::from(run.stopped_at_goal);
                    }
                    (Err(error), Err(single)) => assert_eq!(error.to_string(), single.to_string(), "run {i}"),
                    (outcome, single) => panic!("run {i}: batch {:?}, single {:?}", outcome.is_ok(), single.is_ok()),
                }
            }
            assert!(batch[3].is_err() && batch[14].is_ok());
            assert!(options.stop_at_goal.is_none() || stopped > n / 2, "the runs stop at the goal: {stopped}");
        }
    }
}
