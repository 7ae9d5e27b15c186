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

use std::cmp::Reverse;

use radix_heap::RadixHeapMap;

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

const SQRT2: f64 = std::f64::consts::SQRT_2;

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

/// Lines of free cells as bits, with a blocked border: bit `p` of line `l` is the cell at
/// position `p − 1` of line `l − 1` (lines 0 and n + 1, positions 0 and len + 1 are blocked).
struct BitLines {
    words: usize,
    bits: Vec<u64>,
}

impl BitLines {
    #[inline(always)]
    fn word(&self, line: usize, k: usize) -> u64 {
        self.bits[line * self.words + k]
    }

    #[inline(always)]
    fn free(&self, line: usize, p: usize) -> bool {
        (self.word(line, p / 64) >> (p % 64)) & 1 == 1
    }

    /// Bits p − 1, p and p + 1 of `line` (the padding keeps them inside it).
    #[inline(always)]
    fn three(&self, line: usize, p: usize) -> usize {
        let k = line * self.words + (p - 1) / 64;
        let pair = u128::from(self.bits[k]) | u128::from(self.bits.get(k + 1).copied().unwrap_or(0)) << 64;
        (pair >> ((p - 1) % 64)) as usize & 7
    }

    /// A straight run along `line` from position `p` (excluded): the first position where a
    /// neighbour line is forced open (free beside it, blocked one step behind) or that is
    /// `target`; `None` when a blocked cell comes first. `forward`: toward larger positions.
    #[inline(always)]
    fn jump(&self, line: usize, p: usize, forward: bool, target: usize) -> Option<usize> {
        let target_bit = |k: usize| if target / 64 == k { 1u64 << (target % 64) } else { 0 };
        if forward {
            let (mut k, mut mask) = ((p + 1) / 64, !0u64 << ((p + 1) % 64));
            loop {
                let (here, above, below) = (self.word(line, k), self.word(line + 1, k), self.word(line - 1, k));
                let carry = |l: usize| if k > 0 { self.word(l, k - 1) >> 63 } else { 0 };
                let behind_above = (above << 1) | carry(line + 1);
                let behind_below = (below << 1) | carry(line - 1);
                let events = mask & (!here | (above & !behind_above) | (below & !behind_below) | target_bit(k));
                if events != 0 {
                    let q = 64 * k + events.trailing_zeros() as usize;
                    return ((here >> (q % 64)) & 1 == 1).then_some(q);
                }
                (k, mask) = (k + 1, !0);
            }
        } else {
            let (mut k, mut mask) = ((p - 1) / 64, !0u64 >> (63 - (p - 1) % 64));
            loop {
                let (here, above, below) = (self.word(line, k), self.word(line + 1, k), self.word(line - 1, k));
                let carry = |l: usize| if k + 1 < self.words { self.word(l, k + 1) << 63 } else { 0 };
                let behind_above = (above >> 1) | carry(line + 1);
                let behind_below = (below >> 1) | carry(line - 1);
                let events = mask & (!here | (above & !behind_above) | (below & !behind_below) | target_bit(k));
                if events != 0 {
                    let q = 64 * k + 63 - events.leading_zeros() as usize;
                    return ((here >> (q % 64)) & 1 == 1).then_some(q);
                }
                (k, mask) = (k - 1, !0);
            }
        }
    }
}

/// The eight moves, straight ones first: a direction set is a byte, bit i for `MOVES[i]`.
const MOVES: [(isize, isize); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)];

/// Arrival index of the start, which searches every free move.
const FROM_START: usize = 8;

/// `SUCCESSORS[arrival][neighbourhood]`: the directions to search from a jump point reached by
/// `MOVES[arrival]` (or the start), given its 3 × 3 neighbourhood as 9 bits (bit 3(dy + 1) +
/// dx + 1 set where cell (dx, dy) is free). After a diagonal move: its two straight parts and
/// itself; after a straight move: straight on, and the turns that an obstacle behind a free
/// side cell forces. Only moves that are free (diagonals with both cells beside them free) stay.
const SUCCESSORS: [[u8; 512]; 9] = successors();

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

/// Bits 0..8 of the result are the eight flags (0 or 1 bytes) packed in `bytes`.
fn pack8(bytes: u64) -> u64 {
    bytes.wrapping_mul(0x0102_0408_1020_4080) >> 56
}

/// Up to 64 flags as the bits of a word, flag i at bit i.
fn pack64(flags: &[bool]) -> u64 {
    let mut eights = flags.chunks_exact(8);
    let mut word = 0;
    for (j, eight) in eights.by_ref().enumerate() {
        let eight: [bool; 8] = eight.try_into().expect("chunks of 8");
        word |= pack8(u64::from_le_bytes(eight.map(u8::from))) << (8 * j);
    }
    let at = flags.len() - eights.remainder().len();
    for (j, &flag) in eights.remainder().iter().enumerate() {
        word |= u64::from(flag) << (at + j);
    }
    word
}

/// Transposes a 64 × 64 bit block in place: bit c of `a[r]` becomes bit r of `a[c]`
/// (the recursive block swap of Warren, Hacker's Delight §7-3).
fn transpose64(a: &mut [u64; 64]) {
    let (mut j, mut m) = (32, 0x0000_0000_FFFF_FFFFu64);
    while j != 0 {
        let mut k = 0;
        while k < 64 {
            let t = ((a[k] >> j) ^ a[k + j]) & m;
            a[k] ^= t << j;
            a[k + j] ^= t;
            k = (k + j + 1) & !j;
        }
        j >>= 1;
        m ^= m << j;
    }
}

/// The least cost, as (a, b) for a + √2 b cells, of a path of at least `moves` moves (at least
/// max(dx, dy)) that covers (dx, dy): with d of them diagonal it covers dx + dy ≤ moves + d, so it
/// costs at least moves + (√2 − 1) max(0, dx + dy − moves). With moves = max(dx, dy) it is the
/// octile distance.
fn least_cost(moves: u32, dx: u32, dy: u32) -> (u32, u32) {
    let covered = (dx + dy).max(moves);
    (2 * moves - covered, covered - moves)
}

/// The octile distance between two cells, as (a, b) for a + √2 b cells.
fn octile(from: Cell, to: Cell) -> (u32, u32) {
    let (dx, dy) = (from.0.abs_diff(to.0) as u32, from.1.abs_diff(to.1) as u32);
    least_cost(dx.max(dy), dx, dy)
}

/// a + √2 b.
fn value((a, b): (i64, i64)) -> f64 {
    a as f64 + SQRT2 * b as f64
}

fn wide((a, b): (u32, u32)) -> (i64, i64) {
    (i64::from(a), i64::from(b))
}

/// Entries of a [`MoveCounts`] table: a blocked cell, a free cell outside the labelled region, a
/// free cell inside it not (yet) labelled; from `LABEL` on, `LABEL` + the cell's move count.
const BLOCKED: u32 = 0;
const OUTSIDE: u32 = 1;
const UNLABELLED: u32 = 2;
const LABEL: u32 = 3;

/// Move counts to the goal, labelled breadth-first from it ([`SearchGrid::moves_to`]) over the
/// whole grid or over a region: the cells whose octile distances to start and goal add up to
/// at most a bound, so that a path leaving it costs more than the bound.
struct MoveCounts {
    /// An entry per padded cell.
    table: Vec<u32>,
    /// The moves that every unlabelled cell of the region needs at least; `None` when the
    /// labelling reached every cell of the region connected to the goal.
    beyond: Option<u32>,
    /// The region's bound as (a, b) for a + √2 b cells; `None` for the whole grid.
    bound: Option<(u32, u32)>,
    /// How many cells were labelled.
    labelled: usize,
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
    fn least_cost(&self, cell: Cell, start: Cell, goal: Cell, stride: usize) -> Option<(i64, i64)> {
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

/// A grid prepared for searching: its free cells as bit rows and bit columns.
pub struct SearchGrid {
    width: usize,
    height: usize,
    free_cells: usize,
    rows: BitLines,
    columns: BitLines,
}

impl SearchGrid {
    /// The grid of `width` × `height` cells that are free where `free[row * width + col]`.
    ///
    /// # Panics
    /// When `free.len() != width * height`.
    pub fn new(free: &[bool], width: usize, height: usize) -> Self {
        assert_eq!(free.len(), width * height, "free must hold width * height cells");
        let row_words = (width + 2).div_ceil(64);
        let mut rows = vec![0u64; row_words * (height + 2)];
        for (y, line) in free.chunks_exact(width.max(1)).enumerate().take(height) {
            let bits = &mut rows[(y + 1) * row_words..(y + 2) * row_words];
            for (k, chunk) in line.chunks(64).enumerate() {
                // Cell x sits at bit x + 1.
                let word = pack64(chunk);
                bits[k] |= word << 1;
                if let Some(next) = bits.get_mut(k + 1) {
                    *next |= word >> 63;
                }
            }
        }
        let column_words = (height + 2).div_ceil(64);
        let mut columns = vec![0u64; column_words * (width + 2)];
        let mut block = [0u64; 64];
        for i in 0..column_words {
            for j in 0..row_words {
                for (r, word) in block.iter_mut().enumerate() {
                    let line = 64 * i + r;
                    *word = if line < height + 2 { rows[line * row_words + j] } else { 0 };
                }
                transpose64(&mut block);
                for (c, &word) in block.iter().enumerate() {
                    let line = 64 * j + c;
                    if line < width + 2 {
                        columns[line * column_words + i] = word;
                    }
                }
            }
        }
        SearchGrid {
            width,
            height,
            free_cells: rows.iter().map(|w| w.count_ones() as usize).sum(),
            rows: BitLines { words: row_words, bits: rows },
            columns: BitLines { words: column_words, bits: columns },
        }
    }

    /// The search grid of an occupancy grid: its free cells (unknown ones are blocked).
    pub fn of(grid: &OccupancyGrid) -> Self {
        let free: Vec<bool> = grid.cells().iter().map(|&c| c == super::Occupancy::Free).collect();
        SearchGrid::new(&free, grid.width(), grid.height())
    }

    /// Whether the padded cell (x, y) is free.
    #[inline(always)]
    fn free(&self, x: usize, y: usize) -> bool {
        self.rows.free(y, x)
    }

    /// The shortest path from `start` to `goal` ((column, row) cells, both free); `None` when
    /// the goal cannot be reached. [`astar`] checks the ends and says which is wrong.
    ///
    /// # Panics
    /// When `start` or `goal` lies outside the grid.
    pub fn shortest_path(&self, start: Cell, goal: Cell) -> Option<GridPath> {
        for (name, (x, y)) in [("start", start), ("goal", goal)] {
            assert!(
                x < self.width && y < self.height,
                "{name} ({x}, {y}) outside the {}x{} grid",
                self.width,
                self.height
            );
        }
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
        // The move counts to the goal, once the search has labelled them.
        let mut counts: Option<MoveCounts> = None;
        // f = a + √2 b as the integers (a, b): the moves so far plus the heuristic's (the octile
        // distance, or the bound from the move counts), so that equal f are found equal; None
        // when the goal cannot be reached from `cell`.
        let exact_f = |counts: &Option<MoveCounts>, cell: Cell, straight: u32, diagonal: u32| {
            let (a, b) = match counts {
                None => wide(octile(cell, goal)),
                Some(counts) => counts.least_cost(cell, start, goal, stride)?,
            };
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
                    counts = Some(labels);
                    open.clear();
                    for j in pending {
                        let n = &nodes[j as usize];
                        if let (false, Some(f)) =
                            (n.closed, exact_f(&counts, (n.x as usize, n.y as usize), n.straight, n.diagonal))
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
            let Some(f_now) = exact_f(&counts, (x, y), straight, diagonal) else { continue };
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
                let Some(f) = exact_f(&counts, (jx, jy), cost.0, cost.1) else { continue };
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

    /// The padded cells (lo..=hi, y) whose octile distances to `start` and `goal` add up to at
    /// most `bound` (lo > hi when none).
    fn ellipse_line(&self, y: usize, start: Cell, goal: Cell, bound: (u32, u32)) -> (usize, usize) {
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
    fn moves_to(&self, goal: Cell, start: Cell, bound: Option<(u32, u32)>) -> MoveCounts {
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

/// A* from `start` to `goal` on cells where `free[row * width + col]`; `None` when no path.
pub fn astar_cells(free: &[bool], width: usize, height: usize, start: Cell, goal: Cell) -> Option<GridPath> {
    SearchGrid::new(free, width, height).shortest_path(start, goal)
}

/// A* for many (start, goal) pairs on one grid, in parallel: each pair's cost in cells (None
/// when unreachable) and expansions.
pub fn astar_many(free: &[bool], width: usize, height: usize, pairs: &[(Cell, Cell)]) -> Vec<(Option<f64>, usize)> {
    use rayon::prelude::*;
    let grid = SearchGrid::new(free, width, height);
    pairs
        .par_iter()
        .map(|&(start, goal)| match grid.shortest_path(start, goal) {
            Some(path) => (Some(path.cost_cells), path.expansions),
            None => (None, 0),
        })
        .collect()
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
    search.shortest_path(ends[0], ends[1]).ok_or_else(|| {
        Error::Infeasible(format!(
            "the goal ({:?}, {:?}) is unreachable from the start ({:?}, {:?}): no free path on the inflated map",
            goal[0], goal[1], start[0], start[1]
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::{least_cost, octile, value, wide, SearchGrid, FROM_START, MOVES, SQRT2, SUCCESSORS, UNLABELLED};
    use rand::{rngs::StdRng, Rng, SeedableRng};

    #[test]
    fn least_cost_of_the_fewest_moves_is_the_octile_distance() {
        for (dx, dy) in [(0, 0), (3, 0), (0, 5), (4, 4), (7, 2), (2, 9), (1000, 999)] {
            let octile = f64::from(dx.max(dy)) + (SQRT2 - 1.0) * f64::from(dx.min(dy));
            assert!((value(wide(least_cost(dx.max(dy), dx, dy))) - octile).abs() < 1e-9, "({dx}, {dy})");
        }
        // More moves than the octile path needs: straight ones replace diagonals, then every
        // move is straight.
        assert_eq!(least_cost(5, 4, 2), (4, 1));
        assert_eq!(least_cost(6, 4, 2), (6, 0));
        assert_eq!(least_cost(9, 4, 2), (9, 0));
    }

    /// Every padded cell's cost to `goal` by Dijkstra with the move rule, written out again.
    fn costs_to(free: &dyn Fn(usize, usize) -> bool, s: usize, lines: usize, goal: (usize, usize)) -> Vec<f64> {
        let mut cost = vec![f64::INFINITY; s * lines];
        let mut heap = std::collections::BinaryHeap::new();
        cost[goal.1 * s + goal.0] = 0.0;
        heap.push((std::cmp::Reverse(0u64), goal));
        while let Some((std::cmp::Reverse(bits), (x, y))) = heap.pop() {
            let c = f64::from_bits(bits);
            if c > cost[y * s + x] {
                continue;
            }
            for (dx, dy) in MOVES {
                let (nx, ny) = (x.wrapping_add_signed(dx), y.wrapping_add_signed(dy));
                let diagonal = dx != 0 && dy != 0;
                if !free(nx, ny) || (diagonal && !(free(nx, y) && free(x, ny))) {
                    continue;
                }
                let next = c + if diagonal { SQRT2 } else { 1.0 };
                if next < cost[ny * s + nx] {
                    cost[ny * s + nx] = next;
                    heap.push((std::cmp::Reverse(next.to_bits()), (nx, ny)));
                }
            }
        }
        cost
    }

    #[test]
    fn move_count_bounds_are_admissible_and_consistent_over_the_grid_and_a_region() {
        let mut rng = StdRng::seed_from_u64(4);
        let (mut unlabelled, mut leaving, mut short_bounds) = (0, 0, 0);
        for case in 0..120 {
            let (w, h) = (rng.random_range(1..70), rng.random_range(1..70));
            let density = [0.1, 0.3, 0.45][case % 3];
            let cells: Vec<bool> = (0..w * h).map(|_| !rng.random_bool(density)).collect();
            let grid = SearchGrid::new(&cells, w, h);
            let (s, lines) = (w + 2, h + 2);
            let free = |x: usize, y: usize| grid.free(x, y);
            let pick = |rng: &mut StdRng| (rng.random_range(1..=w), rng.random_range(1..=h));
            let (goal, start) = (pick(&mut rng), pick(&mut rng));
            if !free(goal.0, goal.1) || !free(start.0, start.1) {
                continue;
            }
            let cost = costs_to(&free, s, lines, goal);
            // Every other case over a region, bounded within 10 % of the start's cost either side
            // (or up to 20 cells above the octile distance when the goal is out of its reach).
            let span = value(wide(octile(start, goal)));
            let to_start = cost[start.1 * s + start.0];
            let bound = (case % 2 == 1).then(|| {
                let bound = if to_start.is_finite() {
                    to_start * rng.random_range(0.9..1.1)
                } else {
                    span + rng.random_range(0.0..20.0)
                };
                (bound.max(span).ceil() as u32, 0)
            });
            short_bounds += usize::from(bound.is_some_and(|b| f64::from(b.0) < to_start));
            let counts = grid.moves_to(goal, start, bound);
            let estimate = |x: usize, y: usize| counts.least_cost((x, y), start, goal, s).map(value);
            for y in 1..=h {
                for x in (1..=w).filter(|&x| free(x, y)) {
                    let Some(here) = estimate(x, y) else {
                        assert!(cost[y * s + x].is_infinite(), "case {case}: ({x}, {y}) reaches the goal");
                        continue;
                    };
                    unlabelled += usize::from(counts.table[y * s + x] == UNLABELLED);
                    if let Some(b) = bound {
                        let leaving_bound = f64::from(b.0) - value(wide(octile(start, (x, y))));
                        leaving += usize::from((leaving_bound - here).abs() < 1e-9);
                    }
                    assert!(here <= cost[y * s + x] + 1e-9, "case {case}: ({x}, {y}) {here} > {}", cost[y * s + x]);
                    for (dx, dy) in MOVES {
                        let (nx, ny) = (x.wrapping_add_signed(dx), y.wrapping_add_signed(dy));
                        let diagonal = dx != 0 && dy != 0;
                        if !free(nx, ny) || (diagonal && !(free(nx, y) && free(x, ny))) {
                            continue;
                        }
                        let step = if diagonal { SQRT2 } else { 1.0 };
                        let there = estimate(nx, ny).expect("a neighbour reaches the goal too");
                        assert!(here <= step + there + 1e-9, "case {case}: inconsistent at ({x}, {y})");
                    }
                }
            }
        }
        assert!(unlabelled > 1000, "the labelling stops at the start: {unlabelled}");
        assert!(leaving > 1000 && short_bounds > 10, "the region's bound binds: {leaving}, {short_bounds}");
    }

    #[test]
    fn ellipse_lines_hold_exactly_the_cells_within_the_bound() {
        let mut rng = StdRng::seed_from_u64(8);
        // The octile distance written out again.
        let octile = |a: (usize, usize), b: (usize, usize)| {
            let (dx, dy) = (a.0.abs_diff(b.0) as f64, a.1.abs_diff(b.1) as f64);
            dx.max(dy) + (SQRT2 - 1.0) * dx.min(dy)
        };
        let mut inside = 0;
        for _ in 0..2000 {
            let (w, h) = (rng.random_range(1..60), rng.random_range(1..60));
            let grid = SearchGrid::new(&vec![true; w * h], w, h);
            let pick = |rng: &mut StdRng| (rng.random_range(1..=w), rng.random_range(1..=h));
            let (start, goal) = (pick(&mut rng), pick(&mut rng));
            let bound = (octile(start, goal) + rng.random_range(0.0..30.0)).ceil() as u32;
            for y in 0..h + 2 {
                let (lo, hi) = grid.ellipse_line(y, start, goal, (bound, 0));
                for x in 0..w + 2 {
                    let within = octile(start, (x, y)) + octile((x, y), goal) <= f64::from(bound) + 1e-9;
                    assert_eq!(lo <= x && x <= hi, within, "{start:?} {goal:?} {bound}: ({x}, {y}) in {lo}..={hi}");
                    inside += usize::from(within);
                }
            }
        }
        assert!(inside > 100_000, "{inside}");
    }

    /// The neighbourhood code with every cell free but `blocked`.
    fn code(blocked: &[(isize, isize)]) -> usize {
        blocked.iter().fold(511, |c, &(dx, dy)| c & !(1 << ((dy + 1) * 3 + dx + 1)))
    }

    fn directions(arrival: usize, blocked: &[(isize, isize)]) -> Vec<(isize, isize)> {
        let set = SUCCESSORS[arrival][code(blocked)];
        MOVES.iter().enumerate().filter(|&(i, _)| set >> i & 1 == 1).map(|(_, &m)| m).collect()
    }

    fn arrival(m: (isize, isize)) -> usize {
        MOVES.iter().position(|&d| d == m).unwrap()
    }

    #[test]
    fn successors_follow_the_jump_point_rules() {
        // In the open: every move from the start; straight on after a straight move; the
        // diagonal and its two parts after a diagonal move.
        assert_eq!(directions(FROM_START, &[]).len(), 8);
        assert_eq!(directions(arrival((1, 0)), &[]), [(1, 0)]);
        assert_eq!(directions(arrival((1, 1)), &[]), [(1, 0), (0, 1), (1, 1)]);
        // Heading east with the cell behind on the north side blocked: north and north-east
        // are forced open.
        assert_eq!(directions(arrival((1, 0)), &[(-1, 1)]), [(1, 0), (0, 1), (1, 1)]);
        // The same for north with the cell behind on the west side blocked.
        assert_eq!(directions(arrival((0, 1)), &[(-1, -1)]), [(-1, 0), (0, 1), (-1, 1)]);
        // A blocked side cell forces nothing, and blocks the diagonals beside it.
        assert_eq!(directions(arrival((1, 0)), &[(-1, 1), (0, 1)]), [(1, 0)]);
        assert_eq!(directions(FROM_START, &[(1, 0)]), [(-1, 0), (0, 1), (0, -1), (-1, 1), (-1, -1)]);
        // No corner cutting: north-east needs east and north free.
        assert_eq!(directions(arrival((1, 1)), &[(1, 0)]), [(0, 1)]);
    }
}
