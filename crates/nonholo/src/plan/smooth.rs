//! Smoothing of a grid path: shortcut it by line of sight, run a C² cubic spline through the
//! remaining waypoints (by chord length, clamped to the start and goal headings), and check
//! the spline against the inflated map; where it would hit an obstacle, put back the grid
//! path's points of that stretch (smooth less) and check again. A colliding path is never
//! returned.

use super::astar::{astar, GridPath};
use super::grid::OccupancyGrid;
use crate::error::{Error, Result};
use crate::path::{Path, SplinePath};
use crate::quadrature::{knot_interval, uniform_knots};

/// Whether the straight segment a→b stays in free cells (sampled every quarter cell).
fn line_of_sight(grid: &OccupancyGrid, a: [f64; 2], b: [f64; 2]) -> bool {
    let steps = ((a[0] - b[0]).hypot(a[1] - b[1]) / (0.25 * grid.resolution())).ceil().max(1.0) as usize;
    (0..=steps).all(|k| {
        let w = k as f64 / steps as f64;
        grid.is_free_at(a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]))
    })
}

/// The u of the first sample of `path` on `(u0, u1)` (every quarter cell) in a blocked cell,
/// if any.
pub(crate) fn first_collision(grid: &OccupancyGrid, path: &SplinePath, (u0, u1): (f64, f64)) -> Option<f64> {
    let steps = ((u1 - u0) / (0.25 * grid.resolution())).ceil().max(1.0) as usize;
    uniform_knots((u0, u1), steps).find(|&u| {
        let p = path.position(u);
        !grid.is_free_at(p[0], p[1])
    })
}

/// Smooths `grid_path` (from A* on the inflated `grid`) from the pose `start` to the pose
/// `goal` (x, y, θ) into a spline that stays in free cells of `grid`.
pub fn smooth_path(grid: &OccupancyGrid, grid_path: &GridPath, start: [f64; 3], goal: [f64; 3]) -> Result<SplinePath> {
    // Dense waypoints: the exact start, the interior cell centres, the exact goal.
    let n = grid_path.cells.len();
    let mut dense = vec![[start[0], start[1]]];
    dense.extend(grid_path.cells.iter().take(n.saturating_sub(1)).skip(1).map(|&c| grid.centre_of(c)));
    dense.push([goal[0], goal[1]]);
    dense.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9);
    if dense.len() < 2 {
        return Err(Error::Infeasible("the start is at the goal: there is no path to smooth".into()));
    }
    // Shortcut: keep the farthest visible waypoint from each kept one.
    let mut keep = vec![0];
    while *keep.last().unwrap_or(&0) < dense.len() - 1 {
        let i = *keep.last().unwrap_or(&0);
        let j = (i + 1..dense.len()).rev().find(|&j| line_of_sight(grid, dense[i], dense[j])).unwrap_or(i + 1);
        keep.push(j);
    }
    loop {
        let points: Vec<[f64; 2]> = keep.iter().map(|&i| dense[i]).collect();
        let spline = SplinePath::new(points, Some(start[2]), Some(goal[2]))?;
        let Some(u) = first_collision(grid, &spline, spline.domain()) else { return Ok(spline) };
        // Smooth less where it hits: put back the dense waypoint halfway along that stretch.
        let stretch = knot_interval(spline.knots(), u);
        let (a, b) = (keep[stretch], keep[stretch + 1]);
        if b - a < 2 {
            return Err(Error::Infeasible(format!(
                "no smooth path clears the obstacles near ({:.3}, {:.3}): the spline through every grid cell still collides",
                spline.position(u)[0],
                spline.position(u)[1]
            )));
        }
        keep.insert(stretch + 1, (a + b) / 2);
    }
}

/// A smooth, collision-free path on `map` from the pose `start` to the pose `goal` (x, y, θ),
/// keeping `clearance` \[m\] (the robot's radius and a margin) from every blocked cell: A* on
/// the map inflated by the clearance, then [`smooth_path`]. The navigator's planning, without
/// a navigator.
pub fn plan_path(map: &OccupancyGrid, start: [f64; 3], goal: [f64; 3], clearance: f64) -> Result<SplinePath> {
    let inflated = map.inflated(clearance)?;
    let grid_path = astar(&inflated, [start[0], start[1]], [goal[0], goal[1]])?;
    smooth_path(&inflated, &grid_path, start, goal)
}
