//! The enclosures of a path's derivatives over an interval hold every value on it (the time
//! scaling's guarantee between knots rests on them), on seeded random paths of every kind; a
//! path without them is scaled at the knots and says so.

use std::f64::consts::PI;

use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::path::{CurvaturePath, FigureEight, Piece, SplinePath};
use nonholo::timing::{time_optimal, time_optimal_under, Constraint, Hold, LateralAccelerationBound, OptimalOptions};
use nonholo::{Path, PathPoint, Robot, TimingLaw};
use rand::{rngs::StdRng, Rng, SeedableRng};

/// Every rate sampled at 400 points of [u0, u1] lies in its enclosure, within rounding.
fn assert_encloses(path: &dyn Path, u0: f64, u1: f64) {
    let bounds = path.rate_bounds(u0, u1).expect("an enclosure");
    for k in 0..=400 {
        let u = u0 + (u1 - u0) * k as f64 / 400.0;
        let r = path.rates(u);
        for (value, range, name) in [
            (r.ds_du, bounds.ds_du, "ds/du"),
            (r.d2s_du2, bounds.d2s_du2, "d2s/du2"),
            (r.dtheta_du, bounds.dtheta_du, "dtheta/du"),
            (r.d2theta_du2, bounds.d2theta_du2, "d2theta/du2"),
        ] {
            let slack = 1e-9 * (1.0 + value.abs());
            assert!(
                range.lo - slack <= value && value <= range.hi + slack,
                "{name}={value} outside [{}, {}] at u={u} of [{u0}, {u1}]",
                range.lo,
                range.hi
            );
        }
    }
}

fn random_intervals(path: &dyn Path, rng: &mut StdRng, count: usize) -> Vec<(f64, f64)> {
    let (a, b) = path.domain();
    (0..count)
        .map(|_| {
            let width = (b - a) * rng.random_range(1e-4..0.05);
            let start = rng.random_range(a..b - width);
            (start, start + width)
        })
        .collect()
}

#[test]
fn enclosures_hold_on_random_paths_of_every_kind() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut paths: Vec<Box<dyn Path>> = Vec::new();
    while paths.len() < 6 {
        let state = |rng: &mut StdRng, v: f64| {
            FlatState::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0), rng.random_range(-PI..PI), v)
        };
        let (v0, v1) = (if rng.random_bool(0.5) { 0.0 } else { 0.5 }, if rng.random_bool(0.5) { 0.0 } else { 0.5 });
        let (start, goal) = (state(&mut rng, v0), state(&mut rng, v1));
        if let Ok(plan) = flat::plan(start, goal, rng.random_range(8.0..20.0), FlatOptions::default()) {
            paths.push(Box::new(plan));
        }
    }
    for _ in 0..6 {
        let mut point = [0.0, 0.0];
        let points: Vec<[f64; 2]> = (0..rng.random_range(3..9))
            .map(|_| {
                point = [point[0] + rng.random_range(0.5..2.0), point[1] + rng.random_range(-1.5..1.5)];
                point
            })
            .collect();
        let heading = rng.random_bool(0.5).then(|| rng.random_range(-1.0..1.0));
        paths.push(Box::new(SplinePath::new(points, heading, None).unwrap()));
        let pieces = (0..rng.random_range(1..6))
            .map(|_| Piece {
                length: rng.random_range(0.2..3.0),
                kappa_start: rng.random_range(-2.0..2.0),
                kappa_end: rng.random_range(-2.0..2.0),
            })
            .collect();
        paths.push(Box::new(CurvaturePath::new([0.0, 0.0, rng.random_range(-PI..PI)], pieces).unwrap()));
    }
    paths.push(Box::new(FigureEight::new([0.0, 0.0], 2.0, 20.0, 2).unwrap()));
    for path in &paths {
        for (u0, u1) in random_intervals(path.as_ref(), &mut rng, 40) {
            assert_encloses(path.as_ref(), u0, u1);
        }
        // Across a breakpoint too, where a derivative jumps.
        for b in path.breakpoints().into_iter().take(5) {
            assert_encloses(path.as_ref(), b - 1e-3, b + 1e-3);
        }
    }
}

/// A path that encloses nothing: a circle, known only point by point.
struct Opaque;

impl Path for Opaque {
    fn domain(&self) -> (f64, f64) {
        (0.0, 3.0)
    }
    fn point(&self, u: f64) -> PathPoint {
        let (sin, cos) = u.sin_cos();
        PathPoint {
            x: cos,
            y: sin,
            theta: u + PI / 2.0,
            dz_du: [-sin, cos],
            d2z_du2: [-cos, -sin],
            ds_du: 1.0,
            dtheta_du: 1.0,
            ..Default::default()
        }
    }
}

#[test]
fn a_path_without_enclosures_is_scaled_at_the_knots_and_says_so() {
    let robot = Robot { v_max: 1.0, omega_max: 0.5, a_max: 0.5, omega_dot_max: 1.0, ..Robot::default() };
    let result = time_optimal(&Opaque, &robot, 0.0, 0.0, OptimalOptions::default()).unwrap();
    let caveat = result.caveat.unwrap();
    assert!(caveat.starts_with("the path gives no enclosure of its derivatives on [0.0, "), "{caveat}");
    let knots = OptimalOptions { hold: Hold::AtKnots, ..Default::default() };
    let arc = CurvaturePath::arc([1.0, 0.0, PI / 2.0], 1.0, 3.0).unwrap();
    let at_knots = time_optimal(&arc, &robot, 0.0, 0.0, knots).unwrap();
    assert_eq!(at_knots.caveat.as_deref(), Some("the bounds were imposed at the knots only (Hold::AtKnots)"));
    assert_eq!(time_optimal(&arc, &robot, 0.0, 0.0, OptimalOptions::default()).unwrap().caveat, None);
    // The same circle both ways: its rates are constant, so the enclosures cost nothing.
    let (opaque, enclosed) = (result.law.duration(), at_knots.law.duration());
    assert!((opaque - enclosed).abs() < 1e-9 * enclosed, "{opaque} vs {enclosed}");
}

#[test]
fn a_constraint_of_ones_own_composes_with_the_robots() {
    // The lateral-acceleration bound added to V alone on an arc of R = 2: V ≤ √(a_lat·R).
    let arc = CurvaturePath::arc([0.0; 3], 2.0, 3.0).unwrap();
    let lateral = LateralAccelerationBound::new(0.32).unwrap();
    let speed = nonholo::timing::constraint::SpeedBound(1.0);
    let accel = nonholo::timing::constraint::AccelerationBound(0.5);
    let constraints: [&dyn Constraint; 3] = [&speed, &accel, &lateral];
    let result = time_optimal_under(&arc, &constraints, 0.0, 0.0, OptimalOptions::default()).unwrap();
    let expected = 6.0 / 0.8 + 0.8 / 0.5;
    assert!((result.law.duration() - expected).abs() < 1e-9 * expected, "{}", result.law.duration());
    assert!(result.active.contains(&"a_lat_max"));
}
