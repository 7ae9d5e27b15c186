//! Many closed-loop runs at once, in parallel over the cores: each is the single run's closed
//! loop ([`closed_loop`](super::closed_loop)'s own period), with its own controller, initial
//! state and noise seed, so a batch equals its runs one by one. The runs go in chunks of
//! [`LANES`], a period of each run of a chunk at a time, so that the reference is sampled once
//! per period for every tracker of it in the chunk.

use rayon::prelude::*;

use super::{side_by_side, ClosedLoop, ClosedLoopOptions, Lane};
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

/// The runs of one chunk, side by side ([`side_by_side`]).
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
    side_by_side(&mut lanes, reference, options);
    lanes.into_iter().map(|lane| lane.map(Lane::finish)).collect()
}
