//! Move counts to the goal, labelled breadth-first from it over the grid or over the octile
//! ellipse that bounds a path's cost, and the heuristic bound they give.

use super::cost::{least_cost, octile, value, wide};
use super::SearchGrid;
use crate::plan::Cell;

/// Entries of a [`MoveCounts`] table: a blocked cell, a free cell outside the labelled region, a
/// free cell inside it not (yet) labelled; from `LABEL` on, `LABEL` + the cell's move count.
pub(super) const BLOCKED: u32 = 0;
pub(super) const OUTSIDE: u32 = 1;
pub(super) const UNLABELLED: u32 = 2;
pub(super) const LABEL: u32 = 3;

/// Move counts to the goal, labelled breadth-first from it ([`SearchGrid::moves_to`]) over the
/// whole grid or over a region: the cells whose octile distances to start and goal add up to
/// at most a bound, so that a path leaving it costs more than the bound.
pub(super) struct MoveCounts {
    /// An entry per padded cell.
    pub(super) table: Vec<u32>,
    /// The moves that every unlabelled cell of the region needs at least; `None` when the
    /// labelling reached every cell of the region connected to the goal.
    beyond: Option<u32>,
    /// The region's bound as (a, b) for a + √2 b cells; `None` for the whole grid.
    pub(super) bound: Option<(u32, u32)>,
    /// How many cells were labelled.
    pub(super) labelled: usize,
}

impl MoveCounts {
    /// A lower bound, as (a, b) for a + √2 b cells, on the cost from padded cell `cell` to
    /// `goal`, consistent from cell to cell; `None` when the goal cannot be reached from it.
    ///
    /// Over the whole grid, the bound of [`least_cost`] from the cell's move count m. Over a
    /// region, m holds for the paths that stay inside it and any other path costs more than the
    /// region's bound − the octile distance from `start`: the lesser of the two bounds (still
    /// consistent, as a cell outside the region has its octile distance to the goal above the
    /// second), and never less than the octile distance to the goal.
    pub(super) fn least_cost(&self, cell: Cell, start: Cell, goal: Cell, stride: usize) -> Option<(i64, i64)> {
        let (dx, dy) = (cell.0.abs_diff(goal.0) as u32, cell.1.abs_diff(goal.1) as u32);
        let to_goal = wide(octile(cell, goal));
        // The moves counted inside the region; None when there are none.
        let moves = match self.table[cell.1 * stride + cell.0] {
            BLOCKED | OUTSIDE => return Some(to_goal),
            UNLABELLED => self.beyond,
            label => Some(label - LABEL),
        };
        let counted = moves.map(|m| wide(least_cost(m.max(dx.max(dy)), dx, dy)));
        let Some(bound) = self.bound else { return counted };
        let (bound, from_start) = (wide(bound), wide(octile(start, cell)));
        let leaving = (bound.0 - from_start.0, bound.1 - from_start.1);
        let least = match counted {
            Some(counted) if value(counted) <= value(leaving) => counted,
            _ => leaving,
        };
        Some(if value(least) > value(to_goal) { least } else { to_goal })
    }
}

impl SearchGrid {
    /// The padded cells (lo..=hi, y) whose octile distances to `start` and `goal` add up to at
    /// most `bound` (lo > hi when none).
    pub(super) fn ellipse_line(&self, y: usize, start: Cell, goal: Cell, bound: (u32, u32)) -> (usize, usize) {
        let limit = value(wide(bound));
        let sum = |x: i64| {
            let to = |(cx, cy): Cell| {
                let (dx, dy) = (x.abs_diff(cx as i64) as u32, y.abs_diff(cy) as u32);
                value(wide(least_cost(dx.max(dy), dx, dy)))
            };
            to(start) + to(goal)
        };
        // Along the line the sum is convex and piecewise linear, with knots where a distance
        // turns from diagonal to straight moves; beyond the outer knots it changes by 2 a cell.
        let (sx, gx) = (start.0 as i64, goal.0 as i64);
        let (ds, dg) = (y.abs_diff(start.1) as i64, y.abs_diff(goal.1) as i64);
        let mut knots = [sx - ds, sx, sx + ds, gx - dg, gx, gx + dg];
        knots.sort_unstable();
        let sums = knots.map(sum);
        let least = (0..6).min_by(|&i, &j| sums[i].total_cmp(&sums[j])).expect("six knots");
        if sums[least] > limit {
            return (1, 0);
        }
        let (mut left, mut right) = (least, least);
        while left > 0 && sums[left - 1] <= limit {
            left -= 1;
        }
        while right < 5 && sums[right + 1] <= limit {
            right += 1;
        }
        // Where the sum reaches the limit going out from knot `inner` (at most the limit) toward
        // knot `outer` (above it), or past the outermost knot.
        let crossing = |inner: usize, outer: Option<usize>, side: f64| match outer {
            Some(o) => {
                knots[inner] as f64 + (limit - sums[inner]) * (knots[o] - knots[inner]) as f64 / (sums[o] - sums[inner])
            }
            None => knots[inner] as f64 + side * (limit - sums[inner]) / 2.0,
        };
        // Rounded outward by 1e-6 against rounding errors.
        let lo = (crossing(left, left.checked_sub(1), -1.0) - 1e-6).ceil();
        let hi = (crossing(right, (right < 5).then_some(right + 1), 1.0) + 1e-6).floor();
        let last = (self.width + 1) as f64;
        (lo.clamp(0.0, last) as usize, hi.clamp(0.0, last) as usize)
    }

    /// The fewest moves from each padded cell to the padded `goal`, labelled breadth-first (8
    /// moves, no corner cutting) until `start` is labelled: past that, cells are left unlabelled.
    /// With a `bound`, only inside the region of [`MoveCounts`] (and the rest of the 64-cell
    /// words it covers); a diagonal move may still pass beside a free cell outside.
    pub(super) fn moves_to(&self, goal: Cell, start: Cell, bound: Option<(u32, u32)>) -> MoveCounts {
        let s = self.width + 2;
        let mut table = vec![BLOCKED; s * (self.height + 2)];
        for (y, line) in table.chunks_exact_mut(s).enumerate() {
            let (lo, hi) = bound.map_or((0, s - 1), |bound| self.ellipse_line(y, start, goal, bound));
            for (k, chunk) in line.chunks_mut(64).enumerate() {
                let word = self.rows.word(y, k);
                let free = if lo <= hi && lo / 64 <= k && k <= hi / 64 { UNLABELLED } else { OUTSIDE };
                for (i, v) in chunk.iter_mut().enumerate() {
                    *v = if (word >> i) & 1 == 1 { free } else { BLOCKED };
                }
            }
        }
        let (goal, start) = (goal.1 * s + goal.0, start.1 * s + start.0);
        table[goal] = LABEL;
        // The layer being expanded is layer[..size]; each of its cells adds at most 8 to the next.
        let (mut layer, mut next) = (vec![goal as u32], Vec::new());
        let (mut size, mut label, mut labelled) = (1, LABEL, 1);
        while size > 0 {
            label += 1;
            if next.len() < 8 * size {
                next.resize(8 * size, 0);
            }
            let mut tail = 0;
            let (cells, out) = (table.as_mut_ptr(), next.as_mut_ptr());
            for &c in &layer[..size] {
                let c = c as usize;
                debug_assert!(c > s && c + s + 1 < table.len());
                // SAFETY: a layer holds the goal and cells unlabelled before, which are free;
                // free cells and the goal (checked inside the grid) are off the blocked border,
                // so c ± 1, c ± s and c ± s ± 1 lie inside `table`. `next` holds 8 slots per cell of the layer and
                // `tail` grows by at most 8 per cell. The writes are branch-free: every
                // neighbour is written (with its own value unless newly labelled) and every
                // candidate stored at `tail`, which only advances past new cells.
                unsafe {
                    let free = |k: usize| *cells.add(k) != BLOCKED;
                    let (east, west, south, north) = (free(c + 1), free(c - 1), free(c + s), free(c - s));
                    let mut visit = |k: usize, allowed: bool| {
                        let v = *cells.add(k);
                        let fresh = allowed & (v == UNLABELLED);
                        *cells.add(k) = if fresh { label } else { v };
                        *out.add(tail) = k as u32;
                        tail += usize::from(fresh);
                    };
                    visit(c + 1, true);
                    visit(c - 1, true);
                    visit(c + s, true);
                    visit(c - s, true);
                    visit(c + s + 1, east & south);
                    visit(c + s - 1, west & south);
                    visit(c - s + 1, east & north);
                    visit(c - s - 1, west & north);
                }
            }
            std::mem::swap(&mut layer, &mut next);
            (size, labelled) = (tail, labelled + tail);
            if table[start] >= LABEL {
                return MoveCounts { table, beyond: Some(label + 1 - LABEL), bound, labelled };
            }
        }
        MoveCounts { table, beyond: None, bound, labelled }
    }
}
