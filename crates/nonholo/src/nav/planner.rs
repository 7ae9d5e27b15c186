//! Where the navigator gets its grid paths: a [`Planner`], A* by default.

use crate::error::Result;
use crate::plan::{astar_on, GridPath, OccupancyGrid, SearchGrid};

/// The navigator's two planning maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// Inflated by the robot's radius and the margin: where it plans.
    Inflated,
    /// Inflated by the radius alone: where it plans from a pose near an obstacle.
    Footprint,
}

/// Finds a path of free cells between world points on one of the navigator's maps.
pub trait Planner: Send {
    /// A path on `grid`, the navigator's `layer`, from `start` to `goal` \[m\]; the error
    /// says which end is off the map or blocked, or that the goal is unreachable.
    fn plan(&mut self, layer: Layer, grid: &OccupancyGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath>;
    /// The maps changed (an obstacle appeared): what was derived from them is stale.
    fn invalidate(&mut self) {}
}

/// A* (see [`crate::plan::astar()`]), keeping each layer's search grid until the map changes.
#[derive(Default)]
pub struct AstarPlanner {
    search: [Option<SearchGrid>; 2],
}

impl Planner for AstarPlanner {
    fn plan(&mut self, layer: Layer, grid: &OccupancyGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath> {
        let search = self.search[layer as usize].get_or_insert_with(|| SearchGrid::of(grid));
        astar_on(search, grid, start, goal)
    }

    fn invalidate(&mut self) {
        self.search = [None, None];
    }
}
