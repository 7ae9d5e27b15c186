//! Many closed-loop runs at once, in parallel over the cores: each is the single run's closed
//! loop ([`closed_loop`](super::closed_loop)'s own period), with its own controller, initial
//! state and noise seed, so a batch equals its runs one by one.
//!
//! Without a record, the runs of a [`LaneLaw`] that track the batch's
//! reference on one robot run in lanes ([`super::lanes`]), vectorized, on the reference's
//! samples computed once. The others go in chunks of [`LANES`], a period of each run of a chunk
//! at a time, so that the reference is sampled once per period for every tracker of it in the
//! chunk.

use rayon::prelude::*;

use super::lanes::{run_group, LaneRun, WIDTH};
use super::{period_time, shares_sample, side_by_side, validate, ClosedLoop, ClosedLoopOptions, Lane};
use crate::control::{reference_at, Controller, LaneGains, LaneLaw};
use crate::error::{Error, Result, MAX_STEPS};
use crate::geometry::Pose;
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::trajectory::{Sample, Trajectory};

/// Runs per chunk: one task of rayon's pool, its runs a period at a time.
pub const LANES: usize = 64;

/// One run of a batch.
pub struct Run<'a> {
    /// Its controller, on whose robot it runs.
    pub controller: &'a mut dyn Controller,
    /// Initial state `[x, y, θ, V]`.
    pub initial: ExtendedState,
    /// Seed of its noise.
    pub seed: u64,
}

/// The runs, each [`closed_loop`](super::closed_loop) with `options` but its own seed, on the
/// cores (rayon's pool). The shared options are checked once, as [`closed_loop`](super::closed_loop)
/// checks them (the same error); each run's own initial state and robot in its result.
pub fn closed_loop_many(
    runs: &mut [Run<'_>],
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Result<Vec<Result<ClosedLoop>>> {
    let steps = validate(options)?;
    if options.record && (steps + 1).saturating_mul(runs.len()) > MAX_STEPS {
        let most = MAX_STEPS / (steps + 1);
        return Err(Error::InvalidInput {
            name: "runs".into(),
            value: runs.len().to_string(),
            allowed: format!(
                "<= {most} at {} periods each when their steps are recorded (at most {MAX_STEPS} in all, as one run); \
                 without the record (the metrics alone) any number",
                steps + 1
            ),
        });
    }
    let (robot, in_lanes, general) = lane_runs(runs, reference, options);
    let mut results: Vec<Option<Result<ClosedLoop>>> = (0..runs.len()).map(|_| None).collect();
    if let (Some(robot), Some(reference)) = (robot, reference) {
        let samples: Vec<_> = (0..=steps).map(|k| reference_at(reference, period_time(k, options))).collect();
        let (mut kanayama, mut flatness) = (Vec::new(), Vec::new());
        for &i in &in_lanes {
            let (initial, seed) = (runs[i].initial, runs[i].seed);
            match runs[i].controller.lane_law().expect("a run in lanes has a lane law") {
                LaneLaw::Kanayama(law) => kanayama.push((i, LaneRun { law, initial, seed })),
                LaneLaw::Flatness(law) => flatness.push((i, LaneRun { law, initial, seed })),
            }
        }
        let kanayama = in_groups(&kanayama, &robot, &samples, goal, options);
        for (i, outcome) in kanayama.into_iter().chain(in_groups(&flatness, &robot, &samples, goal, options)) {
            results[i] = Some(outcome);
        }
    }
    let mut others: Vec<&mut Run<'_>> =
        runs.iter_mut().enumerate().filter(|(i, _)| general.binary_search(i).is_ok()).map(|(_, run)| run).collect();
    let outcomes: Vec<Result<ClosedLoop>> =
        others.par_chunks_mut(LANES).flat_map_iter(|chunk| chunk_of_runs(chunk, reference, goal, options)).collect();
    for (&i, outcome) in general.iter().zip(outcomes) {
        results[i] = Some(outcome);
    }
    Ok(results.into_iter().map(|result| result.expect("every run is in lanes or in a chunk")).collect())
}

/// The runs (each with its index) in groups of [`WIDTH`] on the cores, with their indices.
fn in_groups<G: LaneGains + Send + Sync>(
    lanes: &[(usize, LaneRun<G>)],
    robot: &Robot,
    samples: &[Sample],
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Vec<(usize, Result<ClosedLoop>)> {
    lanes
        .par_chunks(WIDTH)
        .flat_map_iter(|group| {
            let runs: Vec<LaneRun<G>> = group.iter().map(|&(_, run)| run).collect();
            group.iter().map(|&(i, _)| i).zip(run_group(&runs, robot, samples, goal, options))
        })
        .collect()
}

/// The robot of the runs in lanes (a [`LaneLaw`] tracking
/// `reference`, without a record, on the first such run's robot), their indices and those of
/// the others, in order.
fn lane_runs(
    runs: &[Run<'_>],
    reference: Option<&dyn Trajectory>,
    options: &ClosedLoopOptions,
) -> (Option<Robot>, Vec<usize>, Vec<usize>) {
    let eligible = |run: &Run<'_>| {
        !options.record && run.controller.lane_law().is_some() && shares_sample(&*run.controller, reference)
    };
    let robot = runs.iter().find(|run| eligible(run)).map(|run| *run.controller.robot());
    let (in_lanes, others) =
        (0..runs.len()).partition(|&i| eligible(&runs[i]) && Some(*runs[i].controller.robot()) == robot);
    (robot, in_lanes, others)
}

/// The runs of one chunk, side by side ([`side_by_side`]).
fn chunk_of_runs(
    chunk: &mut [&mut Run<'_>],
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Vec<Result<ClosedLoop>> {
    let mut lanes: Vec<Result<Lane<'_>>> = chunk
        .iter_mut()
        .map(|run| {
            let options = ClosedLoopOptions { seed: run.seed, ..*options };
            Lane::new(&mut *run.controller, run.initial, reference, goal, &options)
        })
        .collect();
    side_by_side(&mut lanes, reference, options);
    lanes.into_iter().map(|lane| lane.map(Lane::finish)).collect()
}
