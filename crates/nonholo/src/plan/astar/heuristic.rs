//! The search's heuristic: the octile distance, or the bound from move counts once the cells
//! are labelled.

use super::cost::{octile, wide};
use super::labels::MoveCounts;
use crate::plan::Cell;

/// The search's lower bound on the cost from a cell to the goal: consistent, so the path found
/// is optimal.
pub(super) enum Heuristic {
    /// The octile distance.
    Octile,
    /// The bound from the cells' move counts to the goal ([`MoveCounts::least_cost`]).
    MoveCounts(MoveCounts),
}

impl Heuristic {
    /// The bound from padded cell `cell` to `goal`, as (a, b) for a + √2 b cells; `None` when
    /// the goal cannot be reached from it.
    pub(super) fn to_goal(&self, cell: Cell, start: Cell, goal: Cell, stride: usize) -> Option<(i64, i64)> {
        match self {
            Heuristic::Octile => Some(wide(octile(cell, goal))),
            Heuristic::MoveCounts(counts) => counts.least_cost(cell, start, goal, stride),
        }
    }
}
