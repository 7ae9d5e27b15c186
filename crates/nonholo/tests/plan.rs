//! Grids, A* against an independent Dijkstra, inflation, smoothing.

use std::collections::BinaryHeap;

use nonholo::plan::astar::{astar_cells, GridPath};
use nonholo::plan::{astar, smooth_path, Occupancy, OccupancyGrid, Thresholds};
use nonholo::{Error, Path, Pose};
use rand::{rngs::StdRng, Rng, SeedableRng};

/// Dijkstra with the same move rule, written out independently (no heuristic).
fn dijkstra(free: &[bool], w: usize, h: usize, start: (usize, usize), goal: (usize, usize)) -> Option<f64> {
    let mut dist = vec![f64::INFINITY; w * h];
    let mut heap = BinaryHeap::new();
    dist[start.1 * w + start.0] = 0.0;
    heap.push((std::cmp::Reverse((0.0f64).to_bits()), start));
    while let Some((std::cmp::Reverse(bits), (x, y))) = heap.pop() {
        let d = f64::from_bits(bits);
        if d > dist[y * w + x] {
            continue;
        }
        if (x, y) == goal {
            return Some(d);
        }
        for dx in -1i64..=1 {
            for dy in -1i64..=1 {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 || !free[ny as usize * w + nx as usize] {
                    continue;
                }
                if dx != 0 && dy != 0 && !(free[y * w + nx as usize] && free[ny as usize * w + x]) {
                    continue;
                }
                let nd = d + if dx != 0 && dy != 0 { 2f64.sqrt() } else { 1.0 };
                let i = ny as usize * w + nx as usize;
                if nd < dist[i] {
                    dist[i] = nd;
                    heap.push((std::cmp::Reverse(nd.to_bits()), (nx as usize, ny as usize)));
                }
            }
        }
    }
    None
}

/// A*'s path, checked against Dijkstra: reachable alike, as costly, from start to goal one free
/// move at a time without cutting an occupied corner, and as long as its cost.
fn checked_astar(
    free: &[bool],
    w: usize,
    h: usize,
    start: (usize, usize),
    goal: (usize, usize),
    case: usize,
) -> Option<GridPath> {
    let path = match (dijkstra(free, w, h, start, goal), astar_cells(free, w, h, start, goal).unwrap()) {
        (None, None) => return None,
        (Some(cost), Some(path)) => {
            assert!((path.cost_cells - cost).abs() < 1e-9, "case {case}: {} vs {cost}", path.cost_cells);
            path
        }
        other => panic!("case {case}: {other:?}"),
    };
    assert_eq!(path.cells.first(), Some(&start));
    assert_eq!(path.cells.last(), Some(&goal));
    let mut length = 0.0;
    for pair in path.cells.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let (dx, dy) = (a.0.abs_diff(b.0), a.1.abs_diff(b.1));
        assert!(dx <= 1 && dy <= 1 && dx + dy > 0, "case {case}: a jump");
        assert!(free[b.1 * w + b.0], "case {case}: enters an occupied cell");
        if dx == 1 && dy == 1 {
            assert!(free[a.1 * w + b.0] && free[b.1 * w + a.0], "case {case}: cuts a corner");
        }
        length += if dx + dy == 2 { 2f64.sqrt() } else { 1.0 };
    }
    assert!((length - path.cost_cells).abs() < 1e-9, "case {case}: length {length}");
    Some(path)
}

#[test]
fn astar_is_optimal_on_random_grids() {
    let mut rng = StdRng::seed_from_u64(9);
    let (mut solved, mut relabelled) = (0, 0);
    for case in 0..1500 {
        // Sizes on both sides of the 64-cell words the search packs the grid in; the cluttered
        // ones make the search switch to the move-count heuristic.
        let (w, h) = (rng.random_range(1..140), rng.random_range(1..140));
        let density = [0.0, 0.1, 0.25, 0.4, 0.3][case % 5];
        let free: Vec<bool> = (0..w * h).map(|_| !rng.random_bool(density)).collect();
        let pick = |rng: &mut StdRng| (rng.random_range(0..w), rng.random_range(0..h));
        let (start, goal) = (pick(&mut rng), pick(&mut rng));
        if !free[start.1 * w + start.0] || !free[goal.1 * w + goal.0] {
            continue;
        }
        if let Some(path) = checked_astar(&free, w, h, start, goal, case) {
            relabelled += usize::from(path.labelled > 0);
            solved += 1;
        }
    }
    assert!(solved > 700 && relabelled > 100, "{solved} solved, {relabelled} after labelling move counts");
}

/// A maze of (2k + 1)² cells carved by a seeded depth-first walk: corridors one cell wide.
fn maze(k: usize, rng: &mut StdRng) -> Vec<bool> {
    let n = 2 * k + 1;
    let mut free = vec![false; n * n];
    let mut stack = vec![(0usize, 0usize)];
    free[n + 1] = true;
    while let Some(&(i, j)) = stack.last() {
        let next: Vec<(usize, usize)> = [(0isize, 1isize), (0, -1), (1, 0), (-1, 0)]
            .iter()
            .map(|&(di, dj)| (i.wrapping_add_signed(di), j.wrapping_add_signed(dj)))
            .filter(|&(a, b)| a < k && b < k && !free[(2 * b + 1) * n + 2 * a + 1])
            .collect();
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (a, b) = next[rng.random_range(0..next.len())];
        free[(2 * b + 1) * n + 2 * a + 1] = true;
        free[(b + j + 1) * n + a + i + 1] = true;
        stack.push((a, b));
    }
    free
}

#[test]
fn astar_stays_optimal_after_switching_to_move_counts() {
    let mut rng = StdRng::seed_from_u64(17);
    let mut relabelled = 0;
    // Mazes (a few shortcuts knocked through) and large cluttered grids, where the octile
    // distance is far below the cost and the search labels move counts.
    for case in 0..16 {
        let (w, mut free) = if case % 2 == 0 {
            let k = rng.random_range(20..60);
            (2 * k + 1, maze(k, &mut rng))
        } else {
            let w = rng.random_range(200..320);
            (w, (0..w * w).map(|_| !rng.random_bool(0.3)).collect())
        };
        if case % 4 == 0 {
            for _ in 0..w {
                free[rng.random_range(0..w * w)] = true;
            }
        }
        let cells: Vec<usize> = (0..w * w).filter(|&i| free[i]).collect();
        for _ in 0..4 {
            let pick = |rng: &mut StdRng| {
                let i = cells[rng.random_range(0..cells.len())];
                (i % w, i / w)
            };
            let (start, goal) = (pick(&mut rng), pick(&mut rng));
            if let Some(path) = checked_astar(&free, w, w, start, goal, case) {
                relabelled += usize::from(path.labelled > 0);
            }
        }
    }
    assert!(relabelled >= 20, "{relabelled} searches labelled move counts");
}

#[test]
fn astar_labels_an_ellipse_and_stays_optimal_when_a_wall_forces_the_path_out_of_it() {
    let mut rng = StdRng::seed_from_u64(23);
    let mut solved = 0;
    for case in 0..6 {
        let w = rng.random_range(250..330);
        let mut free: Vec<bool> = (0..w * w).map(|_| !rng.random_bool(0.2)).collect();
        let walled = case % 2 == 1;
        if walled {
            // A wall across the diagonal, open only near the far corners: the path leaves any
            // ellipse around the diagonal.
            for i in w / 8..w - w / 8 {
                free[(w - 1 - i) * w + i] = false;
                free[(w - 1 - i) * w + i - 1] = false;
            }
        }
        let (start, goal) = ((0, 0), (w - 1, w - 1));
        for (x, y) in [(0, 0), (1, 0), (0, 1), (w - 1, w - 1), (w - 2, w - 1), (w - 1, w - 2)] {
            free[y * w + x] = true;
        }
        if let Some(path) = checked_astar(&free, w, w, start, goal, case) {
            let free_cells = free.iter().filter(|&&f| f).count();
            assert!(path.labelled > 0, "case {case}: no labelling");
            solved += 1;
            if walled {
                // Inside the ellipse the start cannot reach the goal: the region, then the whole
                // grid was labelled.
                assert!(path.labelled > free_cells, "case {case}: {} of {free_cells}", path.labelled);
            } else {
                // Over the whole grid the labelling would reach nearly every free cell before
                // the start in the far corner.
                assert!(4 * path.labelled < 3 * free_cells, "case {case}: {} of {free_cells}", path.labelled);
            }
        }
    }
    assert_eq!(solved, 6);
}

#[test]
fn astar_cells_refuses_bad_ends_and_grids_by_name() {
    let message = |r: nonholo::Result<Option<GridPath>>| r.unwrap_err().to_string();
    assert_eq!(
        message(astar_cells(&[true; 6], 3, 2, (0, 0), (3, 1))),
        "goal=(3, 1) must be a (column, row) inside the 3x2 grid"
    );
    let walled = [true, false, true, true, true, true];
    assert_eq!(message(astar_cells(&walled, 3, 2, (1, 0), (2, 1))), "start=(1, 0) must be a free cell");
    assert_eq!(
        message(astar_cells(&[true; 5], 3, 2, (0, 0), (1, 1))),
        "free=5 cells must be width x height = 3x2 cells"
    );
    assert_eq!(message(astar_cells(&[], usize::MAX, 2, (0, 0), (1, 1))).split('=').next(), Some("free"));
}

#[test]
fn astar_finds_an_enclosed_goal_unreachable_after_labelling() {
    // The goal sits in a pocket walled off from a large cluttered grid: the search from the
    // start explores until it labels move counts, which cover the pocket only.
    let mut rng = StdRng::seed_from_u64(5);
    let w = 240;
    let mut free: Vec<bool> = (0..w * w).map(|_| !rng.random_bool(0.25)).collect();
    let goal = (200, 200);
    for y in 197..=203 {
        for x in 197..=203 {
            let ring = x == 197 || x == 203 || y == 197 || y == 203;
            free[y * w + x] = !ring;
        }
    }
    free[0] = true;
    assert_eq!(dijkstra(&free, w, w, (0, 0), goal), None);
    assert_eq!(astar_cells(&free, w, w, (0, 0), goal), Ok(None));
}

#[test]
fn astar_on_open_grids_is_the_octile_distance_at_every_word_boundary() {
    // The search packs rows and columns into 64-cell words; widths and heights around 62..66
    // (64 with the border) put the first and last cells on every side of a boundary.
    for (w, h) in [(1, 1), (1, 70), (70, 1), (62, 63), (63, 62), (64, 65), (65, 66), (66, 64), (127, 129)] {
        let free = vec![true; w * h];
        for (start, goal) in [((0, 0), (w - 1, h - 1)), ((w - 1, 0), (0, h - 1)), ((w / 2, h - 1), (w - 1, 0))] {
            let path = astar_cells(&free, w, h, start, goal).unwrap().unwrap();
            let (dx, dy) = (start.0.abs_diff(goal.0) as f64, start.1.abs_diff(goal.1) as f64);
            let octile = dx.max(dy) + (2f64.sqrt() - 1.0) * dx.min(dy);
            assert!((path.cost_cells - octile).abs() < 1e-9, "{w}x{h} {start:?}->{goal:?}: {}", path.cost_cells);
            assert_eq!((path.cells[0], *path.cells.last().unwrap()), (start, goal));
            assert_eq!(path.cells.len(), dx.max(dy) as usize + 1, "one cell per move");
        }
    }
}

fn grid_from(rows: &[&str], resolution: f64, origin: Pose) -> OccupancyGrid {
    // rows[0] is the top row, as in a picture.
    let (h, w) = (rows.len(), rows[0].len());
    let cells = (0..h)
        .rev()
        .flat_map(|r| rows[r].chars().map(|c| if c == '#' { Occupancy::Occupied } else { Occupancy::Free }))
        .collect();
    OccupancyGrid::new(w, h, resolution, origin, cells).unwrap()
}

#[test]
fn cells_and_world_points_follow_the_origin() {
    let origin = Pose::new(2.0, 3.0, 1.0);
    let grid = grid_from(&["....", "....", "...."], 0.1, origin);
    for (col, row) in [(0, 0), (3, 2), (1, 1)] {
        let [x, y] = grid.centre_of((col, row));
        // Independent: rotate the local centre by the yaw and translate.
        let (u, v) = ((col as f64 + 0.5) * 0.1, (row as f64 + 0.5) * 0.1);
        assert!((x - (2.0 + u * 1f64.cos() - v * 1f64.sin())).abs() < 1e-12);
        assert!((y - (3.0 + u * 1f64.sin() + v * 1f64.cos())).abs() < 1e-12);
        assert_eq!(grid.cell_of(x, y), Some((col, row)));
    }
    assert_eq!(grid.cell_of(1.9, 3.0), None);
}

#[test]
fn image_classification_follows_map_server() {
    // Pixel values across the thresholds; p = (255 − v)/255.
    let pixels = [0u8, 100, 205, 254, 255, 166];
    let grid = OccupancyGrid::from_image(&pixels, 6, 1, 1, 0.05, Pose::default(), Thresholds::default()).unwrap();
    let expected: Vec<Occupancy> = pixels
        .iter()
        .map(|&v| {
            let p = (255.0 - v as f64) / 255.0;
            if p >= 0.65 {
                Occupancy::Occupied
            } else if p <= 0.196 {
                Occupancy::Free
            } else {
                Occupancy::Unknown
            }
        })
        .collect();
    assert_eq!(grid.cells(), &expected[..]);
    let negated = OccupancyGrid::from_image(
        &pixels,
        6,
        1,
        1,
        0.05,
        Pose::default(),
        Thresholds { negate: true, ..Default::default() },
    )
    .unwrap();
    assert_eq!(negated.at((0, 0)), Occupancy::Free);
    assert_eq!(negated.at((4, 0)), Occupancy::Occupied);
    // Image rows are stored top first: the first row is the highest y.
    let two = OccupancyGrid::from_image(&[0, 255], 1, 2, 1, 1.0, Pose::default(), Thresholds::default()).unwrap();
    assert_eq!((two.at((0, 1)), two.at((0, 0))), (Occupancy::Occupied, Occupancy::Free));
    let err = OccupancyGrid::from_image(
        &pixels,
        6,
        1,
        1,
        0.05,
        Pose::default(),
        Thresholds { free: 0.9, ..Default::default() },
    );
    assert_eq!(err.unwrap_err().to_string(), "free_thresh=0.9 must be <= occupied_thresh=0.65");
}

#[test]
fn inflation_blocks_exactly_the_cells_within_the_radius() {
    let mut rng = StdRng::seed_from_u64(2);
    for case in 0..40 {
        let (w, h, res) = (rng.random_range(1..40), rng.random_range(1..30), 0.1);
        let density = rng.random_range(0.0..0.3);
        let cells: Vec<Occupancy> = (0..w * h)
            .map(|_| match rng.random_range(0.0..1.0) {
                p if p < density => Occupancy::Occupied,
                p if p < 1.5 * density => Occupancy::Unknown,
                _ => Occupancy::Free,
            })
            .collect();
        let grid = OccupancyGrid::new(w, h, res, Pose::default(), cells).unwrap();
        // Each cell's distance to the nearest blocked cell's centre, and to the nearest cell
        // beyond the edge (one cell past the nearest border) [m].
        let clearance: Vec<(f64, f64)> = (0..w * h)
            .map(|k| {
                let (col, row) = (k % w, k / w);
                let [x, y] = grid.centre_of((col, row));
                let to_obstacle = (0..w * h)
                    .filter(|&j| grid.at((j % w, j / w)) != Occupancy::Free)
                    .map(|j| {
                        let [ox, oy] = grid.centre_of((j % w, j / w));
                        (x - ox).hypot(y - oy)
                    })
                    .fold(f64::INFINITY, f64::min);
                (to_obstacle, (col.min(row).min(w - 1 - col).min(h - 1 - row) + 1) as f64 * res)
            })
            .collect();
        // Radii between the ties of √k · res, one of them beyond the whole map.
        for radius in [0.0, 0.05, 0.15, 0.25, 0.35, 0.55, 1.05, 100.0] {
            let inflated = grid.inflated(radius).unwrap();
            for (k, &(to_obstacle, to_edge)) in clearance.iter().enumerate() {
                let cell = (k % w, k / w);
                let expected = match grid.at(cell) {
                    Occupancy::Free if to_obstacle <= radius || to_edge <= radius => Occupancy::Occupied,
                    other => other,
                };
                assert_eq!(inflated.at(cell), expected, "case {case}, radius {radius}, cell {cell:?}");
            }
        }
    }
}

#[test]
fn inflating_by_a_radius_beyond_the_map_blocks_every_free_cell() {
    let grid = OccupancyGrid::new(2000, 1500, 0.01, Pose::default(), vec![Occupancy::Free; 2000 * 1500]).unwrap();
    let inflated = grid.inflated(1e300).unwrap();
    assert!(inflated.cells().iter().all(|&c| c == Occupancy::Occupied));
    // One cell in from the edge is free once the radius is below the distance to it.
    let inflated = grid.inflated(0.0099).unwrap();
    assert_eq!(inflated.cells().iter().filter(|&&c| c == Occupancy::Free).count(), 2000 * 1500);
    let inflated = grid.inflated(0.0101).unwrap();
    assert_eq!(inflated.cells().iter().filter(|&&c| c == Occupancy::Free).count(), 1998 * 1498);
}

#[test]
fn smooth_path_is_collision_free_and_meets_the_ends() {
    let rows = [
        "....................",
        "....................",
        "....................",
        "........#...........",
        "........#...........",
        "........#...........",
        "........#######.....",
        "........#...........",
        "........#...........",
        "....................",
        "....................",
        "....................",
    ];
    let grid = grid_from(&rows, 0.25, Pose::default()).inflated(0.25).unwrap();
    let (start, goal) = ([0.6, 0.6, 0.0], [4.4, 2.4, 1.5]);
    let found = astar(&grid, [start[0], start[1]], [goal[0], goal[1]]).unwrap();
    let path = smooth_path(&grid, &found, start, goal).unwrap();
    let (u0, u1) = path.domain();
    for k in 0..=4000 {
        let p = path.point(u0 + (u1 - u0) * k as f64 / 4000.0);
        assert!(grid.is_free_at(p.x, p.y), "collides at ({}, {})", p.x, p.y);
    }
    let (a, b) = (path.point(u0), path.point(u1));
    assert!((a.x - 0.6).abs() < 1e-12 && (b.y - 2.4).abs() < 1e-12);
    assert!(a.theta.abs() < 1e-9 && (b.theta.rem_euclid(2.0 * std::f64::consts::PI) - 1.5).abs() < 1e-9);
    assert!(path.waypoints().len() < found.cells.len(), "shortcut");
}

#[test]
fn astar_says_which_end_is_wrong() {
    let grid = grid_from(&["..#..", "..#..", "....."], 1.0, Pose::default());
    let message = |s: [f64; 2], g: [f64; 2]| astar(&grid, s, g).unwrap_err().to_string();
    assert_eq!(
        message([-1.0, 0.5], [4.5, 0.5]),
        "start=(-1.0, 0.5) must be inside the map: 5x3 cells of 1.0 m from the origin (0.0, 0.0)"
    );
    assert_eq!(
        message([0.5, 0.5], [2.5, 2.5]),
        "goal=(2.5, 2.5) must be in free space, not in an obstacle or its inflated margin (cell (2, 2) is Occupied)"
    );
    let walled = grid_from(&["..#..", "..#..", "..#.."], 1.0, Pose::default());
    assert!(matches!(astar(&walled, [0.5, 0.5], [4.5, 0.5]), Err(Error::Infeasible(_))));
}
