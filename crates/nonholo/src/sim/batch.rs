//! Many closed-loop runs at once, in parallel over the cores: each is the single run's closed
//! loop ([`closed_loop`](super::closed_loop)'s own period), with its own controller, initial
//! state and noise seed, so a batch equals its runs one by one. The runs go in chunks of
//! [`LANES`], a period of each run of a chunk at a time, so that the reference is sampled once
//! per period for every tracker of it in the chunk.

use rayon::prelude::*;

use super::{period_time, reference_at, ClosedLoop, ClosedLoopOptions, Lane};
use crate::control::Controller;
use crate::error::Result;
use crate::geometry::Pose;
use crate::model::ExtendedState;
use crate::trajectory::Trajectory;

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
/// cores (rayon's pool).
pub fn closed_loop_many(
    runs: &mut [Run<'_>],
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Vec<Result<ClosedLoop>> {
    runs.par_chunks_mut(LANES).flat_map_iter(|chunk| chunk_of_runs(chunk, reference, goal, options)).collect()
}

/// The runs of one chunk, side by side.
fn chunk_of_runs(
    chunk: &mut [Run<'_>],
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
    let mut running: Vec<bool> = lanes.iter().map(|lane| lane.is_ok()).collect();
    let steps = lanes.iter().flatten().map(|lane| lane.steps).next().unwrap_or(0);
    for k in 0..=steps {
        let wanted = lanes.iter().zip(&running).any(|(lane, &on)| on && lane.as_ref().is_ok_and(Lane::wants_sample));
        let sample = reference.filter(|_| wanted).map(|r| reference_at(r, period_time(k, options)));
        for (lane, on) in lanes.iter_mut().zip(running.iter_mut()).filter(|(_, on)| **on) {
            let Ok(run) = lane else { continue };
            let sample = sample.as_ref().filter(|_| run.wants_sample());
            match run.period(k, reference, sample) {
                Ok(more) => *on = more,
                Err(error) => {
                    *lane = Err(error);
                    *on = false;
                }
            }
        }
        if !running.contains(&true) {
            break;
        }
    }
    lanes.into_iter().map(|lane| lane.map(Lane::finish)).collect()
}
