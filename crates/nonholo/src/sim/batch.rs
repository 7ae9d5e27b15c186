//! Many closed-loop runs at once, in parallel over the cores: each is [`closed_loop`] itself,
//! with its own controller, initial state and noise seed, so a batch equals its runs one by one.

use rayon::prelude::*;

use super::{closed_loop, ClosedLoop, ClosedLoopOptions};
use crate::control::Controller;
use crate::error::Result;
use crate::geometry::Pose;
use crate::model::ExtendedState;
use crate::trajectory::Trajectory;

/// One run of a batch.
pub struct Run<'a> {
    /// Its controller, on whose robot it runs.
    pub controller: &'a mut dyn Controller,
    /// Initial state `[x, y, θ, V]`.
    pub initial: ExtendedState,
    /// Seed of its noise.
    pub seed: u64,
}

/// The runs, each [`closed_loop`] with `options` but its own seed, on the cores (rayon's pool).
pub fn closed_loop_many(
    runs: &mut [Run<'_>],
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Vec<Result<ClosedLoop>> {
    runs.par_iter_mut()
        .map(|run| {
            let options = ClosedLoopOptions { seed: run.seed, ..*options };
            closed_loop(run.controller, run.initial, reference, goal, &options)
        })
        .collect()
}
