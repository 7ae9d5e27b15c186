//! Costs as a + √2 b cells, held exactly as integers: the least cost of a number of moves,
//! and the octile distance.

use crate::plan::Cell;

pub(super) const SQRT2: f64 = std::f64::consts::SQRT_2;

/// The least cost, as (a, b) for a + √2 b cells, of a path of at least `moves` moves (at least
/// max(dx, dy)) that covers (dx, dy): with d of them diagonal it covers dx + dy ≤ moves + d, so it
/// costs at least moves + (√2 − 1) max(0, dx + dy − moves). With moves = max(dx, dy) it is the
/// octile distance.
pub(super) fn least_cost(moves: u32, dx: u32, dy: u32) -> (u32, u32) {
    let covered = (dx + dy).max(moves);
    (2 * moves - covered, covered - moves)
}

/// The octile distance between two cells, as (a, b) for a + √2 b cells.
pub(super) fn octile(from: Cell, to: Cell) -> (u32, u32) {
    let (dx, dy) = (from.0.abs_diff(to.0) as u32, from.1.abs_diff(to.1) as u32);
    least_cost(dx.max(dy), dx, dy)
}

/// a + √2 b.
pub(super) fn value((a, b): (i64, i64)) -> f64 {
    a as f64 + SQRT2 * b as f64
}

pub(super) fn wide((a, b): (u32, u32)) -> (i64, i64) {
    (i64::from(a), i64::from(b))
}
