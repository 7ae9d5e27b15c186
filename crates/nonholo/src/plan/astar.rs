//! A* on an 8-connected grid: moves cost 1 and √2 cells, a diagonal move needs both cells it
//! passes beside to be free (no cutting of occupied corners), the octile distance is the
//! heuristic (consistent, so the path is optimal) (Hart, Nilsson & Raphael 1968).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::grid::{Cell, OccupancyGrid};
use crate::error::{Error, Result};

/// A grid path and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells from start to goal.
    pub cells: Vec<Cell>,
    /// Cost in cells (1 per straight move, √2 per diagonal).
    pub cost_cells: f64,
    /// Nodes expanded.
    pub expansions: usize,
}

const SQRT2: f64 = std::f64::consts::SQRT_2;

fn octile(a: Cell, b: Cell) -> f64 {
    let (dx, dy) = (a.0.abs_diff(b.0) as f64, a.1.abs_diff(b.1) as f64);
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    hi - lo + SQRT2 * lo
}

/// A* from `start` to `goal` on cells where `free[row * width + col]`; `None` when no path.
pub fn astar_cells(free: &[bool], width: usize, height: usize, start: Cell, goal: Cell) -> Option<GridPath> {
    let index = |c: Cell| c.1 * width + c.0;
    let n = width * height;
    let mut cost = vec![f64::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    cost[index(start)] = 0.0;
    // f ≥ 0, so its bit pattern orders like the value; ties go to the larger g (deeper first).
    open.push(Reverse((octile(start, goal).to_bits(), Reverse(0u64), index(start) as u32)));
    let mut expansions = 0;
    while let Some(Reverse((_, _, node))) = open.pop() {
        let node = node as usize;
        if closed[node] {
            continue;
        }
        closed[node] = true;
        expansions += 1;
        let (x, y) = (node % width, node / width);
        if (x, y) == goal {
            let mut cells = vec![goal];
            let mut at = node;
            while parent[at] != u32::MAX {
                at = parent[at] as usize;
                cells.push((at % width, at / width));
            }
            cells.reverse();
            return Some(GridPath { cells, cost_cells: cost[node], expansions });
        }
        let g = cost[node];
        for (dx, dy) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                continue;
            }
            let next = ny as usize * width + nx as usize;
            if !free[next] || closed[next] {
                continue;
            }
            let diagonal = dx != 0 && dy != 0;
            if diagonal && !(free[y * width + nx as usize] && free[ny as usize * width + x]) {
                continue;
            }
            let candidate = g + if diagonal { SQRT2 } else { 1.0 };
            if candidate < cost[next] {
                cost[next] = candidate;
                parent[next] = node as u32;
                let f = candidate + octile((nx as usize, ny as usize), goal);
                open.push(Reverse((f.to_bits(), Reverse(candidate.to_bits()), next as u32)));
            }
        }
    }
    None
}

/// A* for many (start, goal) pairs on one grid, in parallel: each pair's cost in cells (None
/// when unreachable) and expansions.
pub fn astar_many(free: &[bool], width: usize, height: usize, pairs: &[(Cell, Cell)]) -> Vec<(Option<f64>, usize)> {
    use rayon::prelude::*;
    pairs
        .par_iter()
        .map(|&(start, goal)| match astar_cells(free, width, height, start, goal) {
            Some(path) => (Some(path.cost_cells), path.expansions),
            None => (None, 0),
        })
        .collect()
}

/// A* on `grid` (unknown cells are blocked) between world points; the error says whether the
/// start or the goal is off the map or blocked, or the goal unreachable.
pub fn astar(grid: &OccupancyGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath> {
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
    let free: Vec<bool> = grid.cells().iter().map(|&c| c == super::Occupancy::Free).collect();
    astar_cells(&free, grid.width(), grid.height(), ends[0], ends[1]).ok_or_else(|| {
        Error::Infeasible(format!(
            "the goal ({:?}, {:?}) is unreachable from the start ({:?}, {:?}): no free path on the inflated map",
            goal[0], goal[1], start[0], start[1]
        ))
    })
}
