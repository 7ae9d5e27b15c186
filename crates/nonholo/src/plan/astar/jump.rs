//! The search over jump points (Harabor & Grastien 2011, 2014): which directions to scan
//! from a jump point, the straight and diagonal scans, the A* loop with immediate expansion,
//! its prediction of its own work and the switch to move-count labels, and the path unfolded.

use std::cmp::Reverse;

use radix_heap::RadixHeapMap;

use super::cost::{octile, value, wide};
use super::heuristic::Heuristic;
use super::labels::LABEL;
use super::{GridPath, SearchGrid};
use crate::error::Result;
use crate::plan::Cell;

/// The search predicts its work once it has expanded 1 / `LABEL_CHECK` of the free cells.
const LABEL_CHECK: usize = 128;

/// Labelling this many cells with their move count costs about as much as expanding one jump
/// point (measured on random grids: about 9 ns a cell against 120–250 ns a jump point).
const CELLS_PER_JUMP_POINT: f64 = 16.0;

/// The labelled region's bound exceeds the estimated cost by this fraction of the estimated
/// detour, and 2 cells. A larger margin labels more cells; with a smaller one the estimate falls
/// short more often, which costs expansions near the start (0.1 did best of 0.05, 0.1 and 0.25
/// on random grids and the MovingAI random map).
const BOUND_MARGIN: f64 = 0.1;

/// Past this detour (cost per octile distance) the clutter is maze-like, the detour so far says
/// little about the rest, and the whole grid is labelled.
const MAX_DETOUR: f64 = 1.5;

/// The eight moves, straight ones first: a direction set is a byte, bit i for `MOVES[i]`.
pub(super) const MOVES: [(isize, isize); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)];

/// Arrival index of the start, which searches every free move.
pub(super) const FROM_START: usize = 8;

/// `SUCCESSORS[arrival][neighbourhood]`: the directions to search from a jump point reached by
/// `MOVES[arrival]` (or the start), given its 3 × 3 neighbourhood as 9 bits (bit 3(dy + 1) +
/// dx + 1 set where cell (dx, dy) is free). After a diagonal move: its two straight parts and
/// itself; after a straight move: straight on, and the turns that an obstacle behind a free
/// side cell forces. Only moves that are free (diagonals with both cells beside them free) stay.
pub(super) const SUCCESSORS: [[u8; 512]; 9] = successors();

const fn successors() -> [[u8; 512]; 9] {
    const fn free(code: usize, (dx, dy): (isize, isize)) -> bool {
        (code >> ((dy + 1) * 3 + dx + 1)) & 1 == 1
    }
    const fn bit(d: (isize, isize)) -> u8 {
        let mut i = 0;
        while MOVES[i].0 != d.0 || MOVES[i].1 != d.1 {
            i += 1;
        }
        1 << i
    }
    let mut table = [[0u8; 512]; 9];
    let mut code = 0;
    while code < 512 {
        let mut legal = 0;
        let mut i = 0;
        while i < 8 {
            let (dx, dy) = MOVES[i];
            if free(code, (dx, dy)) && (dx == 0 || dy == 0 || (free(code, (dx, 0)) && free(code, (0, dy)))) {
                legal |= 1 << i;
            }
            i += 1;
        }
        table[FROM_START][code] = legal;
        let mut arrival = 0;
        while arrival < 8 {
            let (dx, dy) = MOVES[arrival];
            let mut set = bit((dx, dy));
            if dx != 0 && dy != 0 {
                set |= bit((dx, 0)) | bit((0, dy));
            } else {
                // Across the move: the two sides; behind: one step back.
                let (across, back) = ((dy, dx), (-dx, -dy));
                let mut side = -1;
                while side <= 1 {
                    let beside = (across.0 * side, across.1 * side);
                    if free(code, beside) && !free(code, (beside.0 + back.0, beside.1 + back.1)) {
                        set |= bit(beside) | bit((beside.0 + dx, beside.1 + dy));
                    }
                    side += 2;
                }
            }
            table[arrival][code] = set & legal;
            arrival += 1;
        }
        code += 1;
    }
    table
}

impl SearchGrid {
    /// The shortest path from `start` to `goal` ((column, row) cells); `None` when the goal
    /// cannot be reached. An end outside the grid or blocked is refused, named.
    pub fn shortest_path(&self, start: Cell, goal: Cell) -> Result<Option<GridPath>> {
        self.check_end("start", start)?;
        self.check_end("goal", goal)?;
        Ok(self.search(start, goal))
    }

    /// [`SearchGrid::shortest_path`] between ends already checked.
    pub(super) fn search(&self, start: Cell, goal: Cell) -> Option<GridPath> {
        /// A jump point's search state; its cost is `straight + √2 diagonal` moves, held exactly.
        struct Node {
            straight: u32,
            diagonal: u32,
            x: u32,
            y: u32,
            parent: u32,
            /// Index in `MOVES` of the move that reached it (`FROM_START` for the start).
            arrival: u8,
            closed: bool,
        }
        const NONE: u32 = u32::MAX;
        let stride = self.width + 2;
        let (gx, gy) = (goal.0 + 1, goal.1 + 1);
        let (sx, sy) = (start.0 + 1, start.1 + 1);
        let (goal, start) = ((gx, gy), (sx, sy));
        // The octile distance until the search has labelled move counts to the goal.
        let mut heuristic = Heuristic::Octile;
        // f = a + √2 b as the integers (a, b): the moves so far plus the heuristic's, so that
        // equal f are found equal; None when the goal cannot be reached from `cell`.
        let exact_f = |heuristic: &Heuristic, cell: Cell, straight: u32, diagonal: u32| {
            let (a, b) = heuristic.to_goal(cell, start, goal, stride)?;
            Some((i64::from(straight) + a, i64::from(diagonal) + b))
        };
        // The octile distance from the start to the goal; of the expanded nodes, the least octile
        // distance to the goal, and that node's cost and octile distance from the start.
        let span = value(wide(octile(start, goal)));
        let (mut closest, mut closest_cost, mut closest_from_start) = (f64::INFINITY, 0.0, 0.0);
        let mut check_at = (self.free_cells / LABEL_CHECK).max(1);
        // Pool index + 1 of each padded cell's node, 0 when unseen (zeroed pages cost nothing
        // until touched).
        let mut seen = vec![0u32; stride * (self.height + 2)];
        let start_node = Node {
            straight: 0,
            diagonal: 0,
            x: sx as u32,
            y: sy as u32,
            parent: NONE,
            arrival: FROM_START as u8,
            closed: false,
        };
        let mut nodes = vec![start_node];
        seen[sy * stride + sx] = 1;
        let mut open = RadixHeapMap::new();
        // Nodes whose f equals the f being expanded: they are expanded next, without the heap.
        let mut level: Vec<u32> = vec![0];
        let (mut expansions, mut labelled) = (0, 0);
        while let Some(k) = level.pop().or_else(|| open.pop().map(|(_, k)| k)) {
            let k = k as usize;
            if expansions == check_at {
                check_at = usize::MAX;
                // Expansions grow with the square of the reach toward the goal: predicted in
                // all, expansions (span / reach)², against the labelling's cost.
                let reach = span - closest;
                if CELLS_PER_JUMP_POINT * expansions as f64 * span * span > self.free_cells as f64 * reach * reach {
                    // The detour so far, carried on to the goal, bounds the region to label.
                    let detour = closest_cost / closest_from_start;
                    let bound = (closest_from_start > 0.0 && detour <= MAX_DETOUR).then(|| {
                        let estimate = span + span * (detour - 1.0) * (1.0 + BOUND_MARGIN) + 2.0;
                        (estimate.ceil() as u32, 0)
                    });
                    let mut labels = self.moves_to(goal, start, bound);
                    if labels.bound.is_some() && labels.table[sy * stride + sx] < LABEL {
                        // Inside the region the start cannot reach the goal.
                        labelled += labels.labelled;
                        labels = self.moves_to(goal, start, None);
                    }
                    labelled += labels.labelled;
                    let pending: Vec<u32> = std::iter::once(k as u32)
                        .chain(level.drain(..))
                        .chain(std::iter::from_fn(|| open.pop().map(|(_, k)| k)))
                        .collect();
                    heuristic = Heuristic::MoveCounts(labels);
                    open.clear();
                    for j in pending {
                        let n = &nodes[j as usize];
                        if let (false, Some(f)) =
                            (n.closed, exact_f(&heuristic, (n.x as usize, n.y as usize), n.straight, n.diagonal))
                        {
                            open.push(Reverse(value(f).to_bits()), j);
                        }
                    }
                    continue;
                }
            }
            let node = &mut nodes[k];
            if node.closed {
                continue;
            }
            node.closed = true;
            expansions += 1;
            let (x, y, straight, diagonal) = (node.x as usize, node.y as usize, node.straight, node.diagonal);
            if (x, y) == (gx, gy) {
                let cost = value(wide((straight, diagonal)));
                let link = |k: usize| (nodes[k].x as usize, nodes[k].y as usize, nodes[k].parent);
                return Some(self.unfold(
                    k,
                    link,
                    GridPath { cells: Vec::new(), cost_cells: cost, expansions, labelled },
                ));
            }
            let Some(f_now) = exact_f(&heuristic, (x, y), straight, diagonal) else { continue };
            let to_goal = value(wide(octile((x, y), goal)));
            if to_goal < closest {
                (closest, closest_cost) = (to_goal, value(wide((straight, diagonal))));
                closest_from_start = value(wide(octile(start, (x, y))));
            }
            let neighbourhood = self.rows.three(y - 1, x) | self.rows.three(y, x) << 3 | self.rows.three(y + 1, x) << 6;
            let mut directions = SUCCESSORS[usize::from(node.arrival)][neighbourhood];
            while directions != 0 {
                let i = directions.trailing_zeros() as usize;
                directions &= directions - 1;
                let (dx, dy) = MOVES[i];
                let diagonal_move = dx != 0 && dy != 0;
                let found = if diagonal_move {
                    self.diagonal_jump(x, y, dx, dy, (gx, gy))
                } else {
                    self.straight_jump(x, y, dx, dy, (gx, gy))
                };
                let Some((jx, jy)) = found else { continue };
                let moves = jx.abs_diff(x).max(jy.abs_diff(y)) as u32;
                let cost = if diagonal_move { (straight, diagonal + moves) } else { (straight + moves, diagonal) };
                let slot = &mut seen[jy * stride + jx];
                let j = match *slot {
                    0 => {
                        let (x, y, parent, arrival) = (jx as u32, jy as u32, k as u32, i as u8);
                        nodes.push(Node { straight: cost.0, diagonal: cost.1, x, y, parent, arrival, closed: false });
                        *slot = nodes.len() as u32;
                        nodes.len() - 1
                    }
                    s => {
                        let other = &mut nodes[s as usize - 1];
                        if other.closed || value(wide(cost)) >= value(wide((other.straight, other.diagonal))) {
                            continue;
                        }
                        (other.straight, other.diagonal, other.parent, other.arrival) =
                            (cost.0, cost.1, k as u32, i as u8);
                        s as usize - 1
                    }
                };
                let Some(f) = exact_f(&heuristic, (jx, jy), cost.0, cost.1) else { continue };
                if f == f_now {
                    level.push(j as u32);
                } else {
                    // f never decreases along the search (the heuristic is consistent), which
                    // the radix heap relies on; `max` guards it against rounding on huge grids.
                    let f = value(f).to_bits();
                    open.push(Reverse(open.top().map_or(f, |top: Reverse<u64>| f.max(top.0))), j as u32);
                }
            }
        }
        None
    }

    /// The straight run from the padded cell (x, y) along (dx, 0) or (0, dy): the first cell that
    /// is the goal or has a forced neighbour; `None` when the run meets a blocked cell first.
    #[inline(always)]
    fn straight_jump(&self, x: usize, y: usize, dx: isize, dy: isize, goal: Cell) -> Option<Cell> {
        if dy == 0 {
            let target = if y == goal.1 { goal.0 } else { usize::MAX };
            self.rows.jump(y, x, dx > 0, target).map(|q| (q, y))
        } else {
            let target = if x == goal.0 { goal.1 } else { usize::MAX };
            self.columns.jump(x, y, dy > 0, target).map(|q| (x, q))
        }
    }

    /// Diagonal moves from the padded cell (x, y) while they are free of corners: the first
    /// cell that is the goal or from which a straight run finds a jump point.
    fn diagonal_jump(&self, mut x: usize, mut y: usize, dx: isize, dy: isize, goal: Cell) -> Option<Cell> {
        loop {
            let (nx, ny) = (x.wrapping_add_signed(dx), y.wrapping_add_signed(dy));
            if !(self.free(nx, y) && self.free(x, ny) && self.free(nx, ny)) {
                return None;
            }
            (x, y) = (nx, ny);
            if (x, y) == goal
                || self.straight_jump(x, y, dx, 0, goal).is_some()
                || self.straight_jump(x, y, 0, dy, goal).is_some()
            {
                return Some((x, y));
            }
        }
    }

    /// `found` with its cells: the path to node `k`, moving one cell at a time between its
    /// jump points.
    fn unfold(&self, k: usize, node: impl Fn(usize) -> (usize, usize, u32), found: GridPath) -> GridPath {
        let (mut x, mut y, mut parent) = node(k);
        let mut cells = vec![(x - 1, y - 1)];
        while parent != u32::MAX {
            let (px, py, next) = node(parent as usize);
            let (dx, dy) = ((px as isize - x as isize).signum(), (py as isize - y as isize).signum());
            while (x, y) != (px, py) {
                (x, y) = (x.wrapping_add_signed(dx), y.wrapping_add_signed(dy));
                cells.push((x - 1, y - 1));
            }
            parent = next;
        }
        cells.reverse();
        GridPath { cells, ..found }
    }
}
