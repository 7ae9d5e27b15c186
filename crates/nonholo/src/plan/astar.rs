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

/// A* from `start` to `goal` on cells where `free[row * width + col]`; `None` when no path.
///
/// The grid is copied into one with a blocked border, so that neighbours need no bounds
/// checks; the open list is a binary heap with lazy deletion, ties broken toward the larger g.
pub fn astar_cells(free: &[bool], width: usize, height: usize, start: Cell, goal: Cell) -> Option<GridPath> {
    /// One cell's search state, 16 bytes: a neighbour test touches one cache line.
    #[derive(Clone, Copy)]
    struct Node {
        cost: f64,
        parent: u32,
        free: bool,
        closed: bool,
    }
    let stride = width + 2;
    let padded_index = |c: Cell| (c.1 + 1) * stride + c.0 + 1;
    let blocked = Node { cost: f64::INFINITY, parent: u32::MAX, free: false, closed: false };
    let mut nodes = vec![blocked; stride * (height + 2)];
    for row in 0..height {
        let line = &mut nodes[(row + 1) * stride + 1..(row + 1) * stride + 1 + width];
        for (node, &f) in line.iter_mut().zip(&free[row * width..(row + 1) * width]) {
            node.free = f;
        }
    }
    let mut heap = BinaryHeap::with_capacity(1024);
    let (start_i, goal_i) = (padded_index(start), padded_index(goal));
    let (goal_x, goal_y) = (goal.0 as isize, goal.1 as isize);
    let heuristic = |x: isize, y: isize| {
        let (dx, dy) = ((x - goal_x).abs() as f64, (y - goal_y).abs() as f64);
        dx.max(dy) + (SQRT2 - 1.0) * dx.min(dy)
    };
    nodes[start_i].cost = 0.0;
    heap.push(Reverse((heuristic(start.0 as isize, start.1 as isize).to_bits(), !0u32, start_i as u32)));
    let mut expansions = 0;
    while let Some(Reverse((_, _, node))) = heap.pop() {
        let node = node as usize;
        if nodes[node].closed {
            continue;
        }
        nodes[node].closed = true;
        expansions += 1;
        if node == goal_i {
            let unpad = |i: usize| (i % stride - 1, i / stride - 1);
            let mut cells = vec![unpad(node)];
            let mut at = node;
            while nodes[at].parent != u32::MAX {
                at = nodes[at].parent as usize;
                cells.push(unpad(at));
            }
            cells.reverse();
            return Some(GridPath { cells, cost_cells: nodes[node].cost, expansions });
        }
        let g = nodes[node].cost;
        let (x, y) = ((node % stride) as isize - 1, (node / stride) as isize - 1);
        let straight =
            [nodes[node + 1].free, nodes[node - 1].free, nodes[node + stride].free, nodes[node - stride].free];
        let mut relax = |next: usize, step: f64, dx: isize, dy: isize| {
            let n = nodes[next];
            let candidate = g + step;
            if n.free && !n.closed && candidate < n.cost {
                nodes[next].cost = candidate;
                nodes[next].parent = node as u32;
                let f = candidate + heuristic(x + dx, y + dy);
                // Ties in f go to the larger g, compared at f32 precision (the order of f is exact).
                heap.push(Reverse((f.to_bits(), !(candidate as f32).to_bits(), next as u32)));
            }
        };
        relax(node + 1, 1.0, 1, 0);
        relax(node - 1, 1.0, -1, 0);
        relax(node + stride, 1.0, 0, 1);
        relax(node - stride, 1.0, 0, -1);
        // A diagonal never cuts an occupied corner: both cells it passes beside must be free.
        if straight[0] && straight[2] {
            relax(node + stride + 1, SQRT2, 1, 1);
        }
        if straight[0] && straight[3] {
            relax(node - stride + 1, SQRT2, 1, -1);
        }
        if straight[1] && straight[2] {
            relax(node + stride - 1, SQRT2, -1, 1);
        }
        if straight[1] && straight[3] {
            relax(node - stride - 1, SQRT2, -1, -1);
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
