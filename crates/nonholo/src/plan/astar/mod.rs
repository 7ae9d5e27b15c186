//! A* on an 8-connected grid: moves cost 1 and √2 cells, a diagonal move needs both cells it
//! passes beside to be free (no cutting of occupied corners), the octile distance is the
//! heuristic (consistent, so the path is optimal) (Hart, Nilsson & Raphael 1968).
//!
//! The search runs over jump points (Harabor & Grastien 2011, with the rules for grids without
//! corner cutting of Harabor & Grastien 2014): of the many equally short orderings of straight
//! and diagonal moves it follows one, diagonal first, and pushes a node only where an obstacle
//! forces a turn. Which directions to search from a jump point is a table lookup by the move
//! that reached it and its 3 × 3 neighbourhood. The grid is held as bit rows and bit columns,
//! so that a straight run is scanned 64 cells at a time; the open list is a radix heap, as f
//! never decreases. Costs are counted exactly in straight and diagonal moves, and a node
//! generated with its parent's f is expanded at once instead of passing through the heap
//! (immediate expansion, evaluated by Bu, Stern, Felner & Holte 2014): it has the least f there
//! is, so its cost is already optimal.
//!
//! Where obstacles force long detours (random clutter, mazes), the octile distance is far below
//! the cost and A* must expand most of the grid. The search therefore predicts its own work: once
//! it has expanded 1/128 of the free cells, the region it has explored reaches a fraction p/D of
//! the octile distance D to the goal, and as that region grows with the square of its reach, about
//! (D/p)² times as many expansions lie ahead. When that exceeds what labelling every free cell
//! would cost, it labels the cells breadth-first from the goal with the fewest moves m to it and
//! continues with a heuristic that counts them: a path of m or more moves, d of them diagonal,
//! covering |dx| + |dy| ≤ m + d, costs at least m + (√2 − 1) max(0, |dx| + |dy| − m). It is
//! consistent and never below the octile distance, so the open list is re-keyed and the search
//! goes on, still optimal, usually with a small fraction of the expansions left.
//!
//! Only cells whose octile distances to start and goal add up to at most an estimate of the
//! cost are labelled (an ellipse in the octile metric, about half the grid for a random grid's
//! diagonal): the detour so far, cost per octile distance covered by the node nearest the goal,
//! carried on to the goal, with a margin. A path that leaves the region costs more than its
//! bound, so the heuristic takes the lesser of the count inside and the bound minus the octile
//! distance from the start: consistent whether or not the estimate holds, only weaker past it.
//!
//! In parts: the grid as bits (`bits.rs`), the costs and the heuristic (`heuristic.rs`), the
//! move-count labels (`labels.rs`), the search over jump points (`jump.rs`); here the API on
//! cells and on world points.

mod bits;
mod cost;
mod heuristic;
mod jump;
mod labels;
#[cfg(test)]
mod tests;

pub use bits::SearchGrid;

use super::grid::{Cell, OccupancyGrid};
use crate::error::{Error, Result};

/// A grid path and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells from start to goal, each one move from the last.
    pub cells: Vec<Cell>,
    /// Cost in cells (1 per straight move, √2 per diagonal).
    pub cost_cells: f64,
    /// Jump points expanded (each stands for the runs scanned from it).
    pub expansions: usize,
    /// Cells labelled with their move count to the goal (0 when the search did not label them);
    /// when the ellipse had to be followed by the whole grid, cells of both count.
    pub labelled: usize,
}

/// A* from `start` to `goal` on cells where `free[row * width + col]`; `None` when no path.
/// Refuses, named, a `free` of the wrong length and an end outside the grid or blocked.
pub fn astar_cells(free: &[bool], width: usize, height: usize, start: Cell, goal: Cell) -> Result<Option<GridPath>> {
    SearchGrid::new(free, width, height)?.shortest_path(start, goal)
}

/// A* for many (start, goal) pairs on one grid, in parallel: each pair's cost in cells (None
/// when unreachable) and expansions.
/// The ends of pair i are checked first, named `queries[i].start` and `queries[i].goal`.
pub fn astar_many(
    free: &[bool],
    width: usize,
    height: usize,
    pairs: &[(Cell, Cell)],
) -> Result<Vec<(Option<f64>, usize)>> {
    use rayon::prelude::*;
    let grid = SearchGrid::new(free, width, height)?;
    for (i, &(start, goal)) in pairs.iter().enumerate() {
        grid.check_end(&format!("queries[{i}].start"), start)?;
        grid.check_end(&format!("queries[{i}].goal"), goal)?;
    }
    Ok(pairs
        .par_iter()
        .map(|&(start, goal)| match grid.search(start, goal) {
            Some(path) => (Some(path.cost_cells), path.expansions),
            None => (None, 0),
        })
        .collect())
}

/// A* on `grid` (unknown cells are blocked) between world points; the error says whether the
/// start or the goal is off the map or blocked, or the goal unreachable.
pub fn astar(grid: &OccupancyGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath> {
    astar_on(&SearchGrid::of(grid), grid, start, goal)
}

/// [`astar`] with the search grid of `grid` made beforehand ([`SearchGrid::of`]), to plan on
/// one map many times.
pub fn astar_on(search: &SearchGrid, grid: &OccupancyGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath> {
    let (x0, y0) = (grid.origin().x, grid.origin().y);
    let mut ends = [(0, 0); 2];
    for (k, (name, p)) in [("start", start), ("goal", goal)].into_iter().enumerate() {
        crate::error::finite(&format!("{name}.x"), p[0])?;
        crate::error::finite(&format!("{name}.y"), p[1])?;
        let cell = grid.cell_of(p[0], p[1]).ok_or_else(|| Error::InvalidInput {
            name: name.into(),
            value: format!("({:?}, {:?})", p[0], p[1]),
            allowed: format!(
                "inside the map: {}x{} cells of {:?} m from the origin ({x0:?}, {y0:?})",
                grid.width(),
                grid.height(),
                grid.resolution()
            ),
        })?;
        if !grid.is_free(cell) {
            return Err(Error::InvalidInput {
                name: name.into(),
                value: format!("({:?}, {:?})", p[0], p[1]),
                allowed: format!(
                    "in free space, not in an obstacle or its inflated margin (cell {cell:?} is {:?})",
                    grid.at(cell)
                ),
            });
        }
        ends[k] = cell;
    }
    search.shortest_path(ends[0], ends[1])?.ok_or_else(|| {
        Error::Infeasible(format!(
            "the goal ({:?}, {:?}) is unreachable from the start ({:?}, {:?}): no free path on the inflated map",
            goal[0], goal[1], start[0], start[1]
        ))
    })
}
