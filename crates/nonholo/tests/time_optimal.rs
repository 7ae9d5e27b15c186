//! Time-optimal scaling: closed forms, grid convergence, bounds between knots, comparison with
//! the lecture's rescaling, infeasible ends.

use std::f64::consts::PI;
use std::sync::Arc;

use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::path::{CircularArc, Segment};
use nonholo::timing::{time_optimal, OptimalOptions, TimeOptimal};
use nonholo::Robot;
use nonholo::{Error, LectureRescaling, Path, PathTrajectory, Trajectory};
use rand::{rngs::StdRng, Rng, SeedableRng};

const INF: f64 = f64::INFINITY;

fn limits(v_max: f64, omega_max: f64, a_max: f64, omega_dot_max: f64) -> Robot {
    Robot { v_max, omega_max, a_max, omega_dot_max, ..Robot::default() }
}

fn solve(path: &dyn Path, l: &Robot, ends: [f64; 2], grid: usize) -> TimeOptimal {
    time_optimal(path, l, ends[0], ends[1], OptimalOptions { grid, ..Default::default() }).unwrap()
}

/// Rest-to-rest duration under v and a on a line of length L: trapezoid or triangle.
fn trapezoid(length: f64, v: f64, a: f64) -> f64 {
    if length >= v * v / a {
        length / v + v / a
    } else {
        2.0 * (length / a).sqrt()
    }
}

#[test]
fn straight_segment_closed_forms() {
    use nonholo::TimingLaw;
    for (length, v, a) in [(10.0, 1.0, 0.5), (2.0, 2.0, 0.5), (7.3, 0.8, 1.7), (1.0, 3.0, 0.2)] {
        let segment = Segment::new(1.0, 2.0, 0.7, length).unwrap();
        let result = solve(&segment, &limits(v, 1.0, a, 1.0), [0.0, 0.0], 1000);
        let expected = trapezoid(length, v, a);
        let error = (result.law.duration() - expected).abs() / expected;
        assert!(result.law.knots().len() < 1200, "refined locally, not everywhere");
        assert!(error < 1e-6, "L={length} v={v} a={a}: {} vs {expected} ({error:e})", result.law.duration());
    }
}

#[test]
fn circular_arc_closed_form() {
    use nonholo::TimingLaw;
    // R = 2, sweep 3 rad: L = 6 m. V ≤ min(v_max, ω_max·R) = 0.6, a ≤ min(a_max, ω̇_max·R) = 0.4.
    let arc = CircularArc::new([0.0, 0.0], 2.0, 0.0, 3.0).unwrap();
    let result = solve(&arc, &limits(1.0, 0.3, 0.5, 0.2), [0.0, 0.0], 1000);
    let expected = trapezoid(6.0, 0.6, 0.4);
    assert!((result.law.duration() - expected).abs() < 1e-6 * expected, "{} vs {expected}", result.law.duration());
    let names: std::collections::HashSet<_> = result.active.iter().copied().collect();
    assert!(names.contains("omega_max") && names.contains("omega_dot_max"), "{names:?}");
    // From a given speed to a given speed: v0 = 0.2, v1 = 0.5, cruise 0.6, a 0.4.
    let result = solve(&arc, &limits(1.0, 0.3, 0.5, 0.2), [0.2, 0.5], 1000);
    let (up, down) = ((0.36 - 0.04) / 0.8, (0.36 - 0.25) / 0.8); // distances to reach and leave 0.6
    let expected = (0.6 - 0.2) / 0.4 + (6.0 - up - down) / 0.6 + (0.6 - 0.5) / 0.4;
    assert!((result.law.duration() - expected).abs() < 1e-6 * expected, "{} vs {expected}", result.law.duration());
}

fn random_plan(rng: &mut StdRng) -> Option<PathTrajectory> {
    let mut state = || {
        let v = if rng.random_bool(0.5) { 0.0 } else { rng.random_range(0.2..1.0) };
        FlatState::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0), rng.random_range(-PI..PI), v)
    };
    let (start, goal) = (state(), state());
    flat::plan(start, goal, rng.random_range(8.0..20.0), FlatOptions::default()).ok().map(PathTrajectory::from_flat)
}

/// On random smooth paths the duration is within 0.1 % of the 10× finer grid, the bounds hold
/// at every instant (dense samples, 8 per interval), and it is never longer than the lecture's
/// rescaling.
#[test]
fn random_paths_converge_and_respect_bounds() {
    use nonholo::TimingLaw;
    let mut rng = StdRng::seed_from_u64(5);
    let mut checked = 0;
    while checked < 6 {
        let Some(plan) = random_plan(&mut rng) else { continue };
        let path = plan.path().as_ref();
        let l = limits(0.8, 1.0, 0.5, 1.5);
        let (v0, v1) = (plan.sample(0.0).v.min(0.3), plan.sample(plan.duration()).v.min(0.3));
        let ends = [
            if path.point(0.0).ds_du == 0.0 { 0.0 } else { v0 },
            if plan.sample(plan.duration()).v == 0.0 { 0.0 } else { v1 },
        ];
        let Ok(coarse) = time_optimal(path, &l, ends[0], ends[1], OptimalOptions::default()) else { continue };
        let fine = solve(path, &l, ends, 10 * coarse.law.knots().len());
        assert_eq!(coarse.caveat, None);
        let (tc, tf) = (coarse.law.duration(), fine.law.duration());
        assert!((tc - tf).abs() <= 1e-3 * tf, "grid convergence: {tc} vs {tf}");
        let reference = plan.with_law(Arc::new(coarse.law.clone()));
        let times = coarse.law.knot_times();
        for (k, w) in times.windows(2).enumerate() {
            let u = reference.law().at_time(w[0]);
            assert_eq!(u[0], coarse.law.knots()[k], "knot {k} of {}", coarse.law.knots().len());
            for j in 0..8 {
                check_bounds(&reference, w[0] + (w[1] - w[0]) * j as f64 / 8.0, &l, 1e-6);
            }
        }
        // The lecture's rescaling ignores acceleration: compare with a_max = ω̇_max = ∞.
        let loose = limits(0.8, 1.0, INF, INF);
        let v_ends = [plan.sample(0.0).v.min(0.8), plan.sample(plan.duration()).v.min(0.8)];
        let lecture = LectureRescaling::new(plan.path().clone(), plan.law().clone(), 0.8, 1.0, None, 4000).unwrap();
        let optimal = solve(path, &loose, v_ends, 1000);
        assert!(
            optimal.law.duration() <= lecture.duration() * (1.0 + 1e-4),
            "{} > {}",
            optimal.law.duration(),
            lecture.duration()
        );
        checked += 1;
    }
}

fn check_bounds(reference: &PathTrajectory, t: f64, l: &Robot, tolerance: f64) {
    let s = reference.sample(t);
    let u = reference.law().at_time(t);
    let p = reference.path().point(u[0]);
    let omega_dot = p.d2theta_du2 * u[1] * u[1] + p.dtheta_du * u[2];
    for (value, bound, name) in
        [(s.v, l.v_max, "V"), (s.omega, l.omega_max, "ω"), (s.a, l.a_max, "a"), (omega_dot, l.omega_dot_max, "ω̇")]
    {
        assert!(value.abs() <= bound * (1.0 + tolerance), "t={t}: |{name}|={} > {bound}", value.abs());
    }
}

#[test]
fn lecture_case_starts_and_ends_at_its_speeds() {
    use nonholo::TimingLaw;
    let plan = PathTrajectory::from_flat(
        flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap(),
    );
    let result = solve(plan.path().as_ref(), &limits(0.5, 1.0, 0.5, 2.0), [0.5, 0.5], 1000);
    let reference = plan.with_law(Arc::new(result.law.clone()));
    assert!(
        (reference.sample(0.0).v - 0.5).abs() < 1e-9 && (reference.sample(reference.duration()).v - 0.5).abs() < 1e-9
    );
    let lecture = LectureRescaling::new(plan.path().clone(), plan.law().clone(), 0.5, 1.0, None, 1000).unwrap();
    assert!(result.law.duration() < lecture.duration(), "{} vs {}", result.law.duration(), lecture.duration());
    assert!(result.active.contains(&"v_max") && result.active.contains(&"omega_max"));
}

#[test]
fn wheel_speed_limit_is_respected() {
    use nonholo::TimingLaw;
    let drive = nonholo::DiffDrive::new(0.05, 0.4, 8.0).unwrap(); // 0.4 m/s straight
    let arc = CircularArc::new([0.0, 0.0], 1.0, 0.0, PI).unwrap();
    let l = Robot { drive: Some(drive), ..limits(1.0, 2.0, 1.0, 5.0) };
    let result = solve(&arc, &l, [0.0, 0.0], 1000);
    // On R = 1 the outer wheel runs at V(1 + b/2R)/r: the cruise speed is 8·0.05/1.2.
    let expected = trapezoid(PI, 0.4 / 1.2, 1.0);
    assert!((result.law.duration() - expected).abs() < 1e-6 * expected, "{} vs {expected}", result.law.duration());
    assert!(result.active.contains(&"wheel_speed_max"));
}

#[test]
fn infeasible_ends_and_bad_limits_say_why() {
    let segment = Segment::new(0.0, 0.0, 0.0, 1.0).unwrap();
    let l = limits(0.5, 1.0, 0.1, 1.0);
    let message = |v0: f64, v1: f64, l: &Robot| match time_optimal(&segment, l, v0, v1, OptimalOptions::default()) {
        Err(e) => (matches!(e, Error::Infeasible(_)), e.to_string()),
        Ok(_) => (false, "accepted".into()),
    };
    assert_eq!(
        message(0.8, 0.0, &l),
        (true, "v_start=0.8 m/s exceeds the bound v_max at the start of the path".into())
    );
    assert_eq!(message(0.0, 0.6, &l), (true, "v_end=0.6 m/s exceeds the bound v_max at the end of the path".into()));
    // Braking from 0.5 m/s at 0.1 m/s² takes 1.25 m; the segment has 1 m: √(2·0.1·1) m/s at most.
    let (infeasible, text) = message(0.5, 0.0, &l);
    assert!(infeasible, "{text}");
    let prefix = "v_start=0.5 m/s cannot be brought within the bounds in time: the path allows at most ";
    let allowed: f64 = text.strip_prefix(prefix).and_then(|t| t.strip_suffix(" m/s there")).unwrap().parse().unwrap();
    assert!((allowed - 0.2f64.sqrt()).abs() < 1e-9, "{text}");
    assert_eq!(message(0.0, 0.0, &limits(INF, 1.0, 1.0, 1.0)), (false, "v_max=inf must be finite [m/s]".into()));
    assert_eq!(
        message(0.0, 0.0, &limits(1.0, 1.0, -1.0, 1.0)),
        (false, "a_max=-1.0 must be > 0 [m/s^2] (inf for no bound)".into())
    );
    assert_eq!(message(-0.1, 0.0, &l), (false, "v_start=-0.1 must be >= 0 [m/s]".into()));
}

#[test]
fn a_slow_start_starts_at_the_fastest_admissible_speed_below_v_start() {
    use nonholo::TimingLaw;
    let slow = OptimalOptions { slow_start: true, ..Default::default() };
    let start_speed = |law: &nonholo::PhaseProfile, path: &dyn Path| law.at_time(0.0)[1] * path.rates(0.0).ds_du;
    // R = 0.2 m and ω_max = 1 rad/s cap V at 0.2 m/s, a at min(a_max, ω̇_max·R) = 0.4 m/s².
    let arc = CircularArc::new([0.0, 0.0], 0.2, 0.0, PI).unwrap();
    let l = limits(1.0, 1.0, 0.5, 2.0);
    let refused = time_optimal(&arc, &l, 0.8, 0.0, OptimalOptions::default()).unwrap_err();
    assert_eq!(refused.to_string(), "v_start=0.8 m/s exceeds the bound omega_max at the start of the path");
    let law = time_optimal(&arc, &l, 0.8, 0.0, slow).unwrap().law;
    assert!((start_speed(&law, &arc) - 0.2).abs() < 1e-9, "{}", start_speed(&law, &arc));
    let expected = (0.2 * PI - 0.05) / 0.2 + 0.5; // cruise at 0.2, brake over 0.05 m in 0.5 s
    assert!((law.duration() - expected).abs() < 1e-6 * expected, "{} vs {expected}", law.duration());
    // Braking-limited: 1 m at 0.1 m/s² to rest allows √0.2 m/s, a uniform deceleration.
    let segment = Segment::new(0.0, 0.0, 0.0, 1.0).unwrap();
    let l = limits(0.5, 1.0, 0.1, 1.0);
    let law = time_optimal(&segment, &l, 0.5, 0.0, slow).unwrap().law;
    assert!((start_speed(&law, &segment) - 0.2f64.sqrt()).abs() < 1e-9);
    assert!((law.duration() - 2.0 / 0.2f64.sqrt()).abs() < 1e-6, "{}", law.duration());
    // An admissible v_start is kept: the same law as without the option.
    let kept = time_optimal(&segment, &l, 0.3, 0.0, slow).unwrap().law;
    let exact = time_optimal(&segment, &l, 0.3, 0.0, OptimalOptions::default()).unwrap().law;
    assert_eq!(kept.duration(), exact.duration());
    assert!((start_speed(&kept, &segment) - 0.3).abs() < 1e-12);
}

/// A line joined to an arc (κ steps from 0 to 1/R): under a bounded ω̇ the law rests at the
/// joint, and ω = κV taken from the motion's headings never steps by more than the bound allows
/// in a sampling period; with ω̇ unbounded it crosses the joint at the arc's cap ω_max·R.
#[test]
fn a_law_rests_where_the_curvature_jumps() {
    use nonholo::path::CurvaturePath;
    use nonholo::TimingLaw;
    let path = CurvaturePath::line([0.0, 0.0, 0.0], 2.0).unwrap();
    let path = path.then(&CurvaturePath::arc([0.0, 0.0, 0.0], 1.5, PI / 2.0).unwrap()).unwrap();
    let robot = limits(1.0, 0.6, 0.5, 0.3);
    let result = solve(&path, &robot, [0.0, 0.0], 1000);
    let joint = result.law.knots().iter().position(|&u| u == 2.0).expect("the joint is a knot");
    assert_eq!(result.speed[joint], 0.0);
    assert_eq!(result.active[joint], "omega_dot_max");
    let reference = PathTrajectory::new(Arc::new(path.clone()), Arc::new(result.law.clone()));
    let (n, duration) = (200_000, result.law.duration());
    let dt = duration / n as f64;
    let theta: Vec<f64> = (0..=n).map(|k| reference.pose(k as f64 * dt).theta).collect();
    let omega: Vec<f64> = theta.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
    let steepest = omega.windows(2).map(|w| ((w[1] - w[0]) / dt).abs()).fold(0.0, f64::max);
    assert!(steepest <= 0.3 * 1.01, "the motion's ω̇ reaches {steepest}");
    let free = solve(&path, &limits(1.0, 0.6, 0.5, INF), [0.0, 0.0], 1000);
    let joint = free.law.knots().iter().position(|&u| u == 2.0).expect("the joint is a knot");
    assert!((free.speed[joint] - 0.9).abs() < 1e-9, "{}", free.speed[joint]);
}

/// A flat plan that stops and reverses (the goal behind a start at rest facing it) is refused
/// as a cusp, wherever the reversal falls between the heading table's knots.
#[test]
fn a_flat_plan_that_reverses_is_refused_as_a_cusp() {
    for (goal, tf) in [(-1.0, 5.0), (-0.3, 2.0), (-7.0, 11.0)] {
        let options = FlatOptions { basis: Some(flat::Basis::Quintic), ..Default::default() };
        let plan = flat::plan(FlatState::new(0.0, 0.0, 0.0, 0.0), FlatState::new(goal, 0.0, 0.0, 0.0), tf, options);
        match plan {
            Err(Error::Infeasible(why)) => assert!(why.contains("stops and reverses"), "{why}"),
            other => panic!("goal {goal}: {:?}", other.map(|_| ())),
        }
    }
}
