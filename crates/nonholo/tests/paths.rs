//! Path derivatives against finite differences of the positions and headings; a path's pose
//! position and ds/du alone equal its point's.

use std::f64::consts::PI;

use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::path::{CircularArc, CurvaturePath, FigureEight, Piece, Segment, SplinePath};
use nonholo::Path;

/// ds/du, dθ/du and their derivatives match central differences of the path itself.
fn check(path: &dyn Path, name: &str) {
    let (u0, u1) = path.domain();
    let h = 1e-5 * (u1 - u0);
    for k in 1..200 {
        let u = u0 + (u1 - u0) * k as f64 / 200.0;
        let (a, p, b) = (path.point(u - h), path.point(u), path.point(u + h));
        assert_eq!(path.pose(u), [p.x, p.y, p.theta], "{name}: the pose alone is the point's, to the bit");
        assert_eq!(path.position(u), [p.x, p.y], "{name}: the position alone is the point's, to the bit");
        assert_eq!(path.position_and_rate(u), ([p.x, p.y], p.ds_du), "{name}: position and ds/du are the point's");
        // z′ and z″ against differences of the positions and of z′, and against the rates:
        // z′ = σ(cos θ, sin θ), z″ = σ′(cos θ, sin θ) + σθ′(−sin θ, cos θ).
        let (sin, cos) = p.theta.sin_cos();
        let scale = 1.0 + p.ds_du.abs();
        for i in 0..2 {
            let difference = ([b.x, b.y][i] - [a.x, a.y][i]) / (2.0 * h);
            assert!((p.dz_du[i] - difference).abs() < 1e-6 * scale, "{name} dz/du[{i}] at {u}");
            assert!(
                (p.dz_du[i] - p.ds_du * [cos, sin][i]).abs() < 1e-9 * scale,
                "{name} dz/du[{i}] = σ·tangent at {u}"
            );
            let difference = (b.dz_du[i] - a.dz_du[i]) / (2.0 * h);
            assert!((p.d2z_du2[i] - difference).abs() < 1e-5 * (1.0 + difference.abs()), "{name} d²z/du²[{i}] at {u}");
            let chain = p.d2s_du2 * [cos, sin][i] + p.ds_du * p.dtheta_du * [-sin, cos][i];
            assert!(
                (p.d2z_du2[i] - chain).abs() < 1e-9 * (1.0 + chain.abs()),
                "{name} d²z/du²[{i}] by the chain rule at {u}"
            );
        }
        let speed = (b.x - a.x).hypot(b.y - a.y) / (2.0 * h);
        assert!((p.ds_du - speed).abs() < 1e-6 * (1.0 + speed), "{name} ds/du at {u}");
        assert!(
            (p.dtheta_du - (b.theta - a.theta) / (2.0 * h)).abs() < 1e-5 * (1.0 + p.dtheta_du.abs()),
            "{name} dθ/du at {u}"
        );
        assert!(
            (p.d2s_du2 - (b.ds_du - a.ds_du) / (2.0 * h)).abs() < 1e-5 * (1.0 + p.d2s_du2.abs()),
            "{name} d²s/du² at {u}"
        );
        let d2 = (b.dtheta_du - a.dtheta_du) / (2.0 * h);
        assert!((p.d2theta_du2 - d2).abs() < 1e-5 * (1.0 + d2.abs()), "{name} d²θ/du² at {u}");
        assert!((b.theta - a.theta).abs() < 0.1, "{name}: heading jumps at {u}");
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        assert!(
            (dy.atan2(dx) - p.theta).rem_euclid(2.0 * PI).min((p.theta - dy.atan2(dx)).rem_euclid(2.0 * PI)) < 1e-6
        );
    }
}

#[test]
fn derivatives_match_finite_differences() {
    check(&FigureEight::new([1.0, -1.0], 2.0, 20.0, 2).unwrap(), "figure eight");
    check(&CircularArc::new([0.0, 0.0], 1.5, 0.2, -5.0).unwrap(), "arc");
    let rest = flat::plan(
        FlatState::new(0.0, 0.0, PI / 2.0, 0.0),
        FlatState::new(3.0, 1.0, -PI, 0.0),
        9.0,
        FlatOptions::default(),
    )
    .unwrap();
    check(&rest, "flat rest to rest");
    let moving = flat::plan(
        FlatState::new(5.0, 0.0, -PI, 0.5),
        FlatState::new(0.0, 2.0, PI - 0.2, 0.3),
        12.0,
        FlatOptions::default(),
    )
    .unwrap();
    check(&moving, "flat westward");
    check(&Segment::new(1.0, 2.0, 0.7, 3.0).unwrap(), "segment");
    let spline = SplinePath::new(vec![[0.0, 0.0], [2.0, 1.0], [3.0, 3.0], [1.0, 4.0]], Some(0.3), None).unwrap();
    check(&spline, "waypoint spline");
    let pieces = vec![
        Piece { length: 2.0, kappa_start: 0.0, kappa_end: 0.8 },
        Piece { length: 1.5, kappa_start: 0.8, kappa_end: -0.5 },
    ];
    check(&CurvaturePath::new([0.0, 1.0, -0.4], pieces).unwrap(), "clothoids");
}

#[test]
fn paths_refuse_a_non_finite_placement() {
    let arc = |centre, start_angle| CircularArc::new(centre, 1.0, start_angle, PI).unwrap_err().to_string();
    assert_eq!(arc([f64::NAN, 0.0], 0.0), "centre[0]=NaN must be finite");
    assert_eq!(arc([0.0, 0.0], f64::INFINITY), "start_angle=inf must be finite");
    let segment = |x, theta| Segment::new(x, 0.0, theta, 1.0).unwrap_err().to_string();
    assert_eq!(segment(f64::NEG_INFINITY, 0.0), "start[0]=-inf must be finite");
    assert_eq!(segment(0.0, f64::NAN), "start[2]=NaN must be finite");
}

#[test]
fn figure_eight_refuses_bad_sizes() {
    assert_eq!(FigureEight::new([0.0, 0.0], -1.0, 10.0, 1).unwrap_err().to_string(), "size=-1.0 must be > 0 [m]");
    assert_eq!(FigureEight::new([0.0, 0.0], 1.0, 10.0, 0).unwrap_err().to_string(), "laps=0 must be >= 1");
    assert_eq!(
        FigureEight::new([0.0, f64::NAN], 1.0, 10.0, 1).unwrap_err().to_string(),
        "centre[1]=NaN must be finite"
    );
    let message = |size, period| FigureEight::new([0.0, 0.0], size, period, 1).unwrap_err().to_string();
    assert_eq!(message(1e300, 10.0), "size=1e300 must be in [1e-100, 1e100] [m]");
    assert_eq!(message(1.0, 1e-300), "period=1e-300 must be in [1e-100, 1e100] [s]");
    for (size, period) in [(1e100, 1e-100), (1e-100, 1e100)] {
        assert_eq!(
            message(size, period),
            format!("a figure eight of size={size:?} m in period={period:?} s turns at rates beyond double precision")
        );
    }
}

#[test]
fn figure_eight_heading_repeats_each_lap() {
    // A million laps: the heading is tabulated over one, so this is as quick as one lap.
    let (period, laps) = (10.0, 1_000_000);
    let eight = FigureEight::new([0.0, 0.0], 1.0, period, laps).unwrap();
    assert_eq!(eight.domain(), (0.0, period * laps as f64));
    for k in 0..=100 {
        let u = period * k as f64 / 100.0;
        for lap in [1, 7, laps - 1] {
            let (first, later) = (eight.point(u), eight.point(u + period * lap as f64));
            assert!((first.theta - later.theta).abs() < 1e-6, "heading at u = {u}, lap {lap}");
            assert!((first.x - later.x).abs() < 1e-6 && (first.y - later.y).abs() < 1e-6);
        }
    }
}

/// A heading that turns too fast to tabulate (the table would need 10¹³ knots, 80 TB) is
/// refused before anything is allocated: found by the fuzz tests as an abort.
#[test]
fn a_heading_too_fast_to_tabulate_is_refused() {
    assert!(nonholo::path::HeadingTable::new((0.0, 10.0), 0.0, &|_| [1.0, 0.0], 1e12).is_none());
    assert!(nonholo::path::HeadingTable::new((0.0, 10.0), 0.0, &|_| [1.0, 0.0], 1.0).is_some());
}

/// The table's heading is the continuous angle of its direction field: a field that winds 57
/// times, sampled between its knots and at any length of the vector.
#[test]
fn heading_table_unwraps_a_winding_direction() {
    let phase = |u: f64| 2.0 + 40.0 * u * u;
    let direction = |u: f64| [(1.0 + u) * phase(u).cos(), (1.0 + u) * phase(u).sin()];
    let table = nonholo::path::HeadingTable::new((0.0, 3.0), phase(0.0), &direction, 240.0).unwrap();
    for k in 0..=30_000 {
        let u = 3.0 * k as f64 / 30_000.0;
        let heading = table.heading(u, direction(u));
        assert!((heading - phase(u)).abs() < 1e-11 * phase(u), "at u={u}: {heading} against {}", phase(u));
    }
}
