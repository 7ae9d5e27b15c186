//! Unit tests of the search's parts against formulas written out again.

use super::cost::{least_cost, octile, value, wide, SQRT2};
use super::jump::{FROM_START, MOVES, SUCCESSORS};
use super::labels::UNLABELLED;
use super::SearchGrid;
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
        let grid = SearchGrid::new(&cells, w, h).unwrap();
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
        let grid = SearchGrid::new(&vec![true; w * h], w, h).unwrap();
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
