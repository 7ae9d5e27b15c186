//! Flatness planning: boundary conditions, the round trip through the model, rest ends,
//! headings across ±π.

use std::f64::consts::PI;

use nonholo::flat::{self, Basis, FlatOptions, FlatState};
use nonholo::{sim, wrap_angle, Error, Path, PathTrajectory, Trajectory};
use rand::{rngs::StdRng, Rng, SeedableRng};

fn random_state(rng: &mut StdRng, rest: bool) -> FlatState {
    let v = if rest { 0.0 } else { rng.random_range(0.2..2.0) };
    FlatState::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0), rng.random_range(-PI..PI), v)
}

/// x(0), ẋ(0), x(t_f), ẋ(t_f) and the headings, to 1e-9, on random plans with every
/// combination of rest ends.
#[test]
fn boundary_conditions_hold_for_random_states() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut checked = 0;
    for case in 0..400 {
        let (rest_start, rest_goal) = (case % 4 == 1 || case % 4 == 3, case % 4 >= 2);
        let start = random_state(&mut rng, rest_start);
        let goal = random_state(&mut rng, rest_goal);
        let tf = rng.random_range(3.0..30.0);
        let plan = match flat::plan(start, goal, tf, FlatOptions::default()) {
            Ok(plan) => plan,
            Err(Error::Infeasible(_)) => continue, // a cusp: refused, never returned
            Err(e) => panic!("{e}"),
        };
        for (t, state) in [(0.0, start), (tf, goal)] {
            let [x, y, xd, yd, ..] = plan.flat_outputs(t);
            let p = plan.point(t);
            assert!((x - state.x).abs() < 1e-9 && (y - state.y).abs() < 1e-9, "case {case} position");
            assert!((xd - state.v * state.theta.cos()).abs() < 1e-9, "case {case} xd");
            assert!((yd - state.v * state.theta.sin()).abs() < 1e-9, "case {case} yd");
            assert!((p.ds_du - state.v).abs() < 1e-9, "case {case} V");
            assert!(
                wrap_angle(p.theta - state.theta).abs() < 1e-9,
                "case {case} θ at t={t}: {} vs {}",
                p.theta,
                state.theta
            );
        }
        assert_eq!(plan.heading(0.0), plan.point(0.0).theta);
        assert!((plan.heading(0.0) - start.theta).abs() < 1e-9, "θ(0) is start.θ itself, not a 2π copy");
        checked += 1;
    }
    assert!(checked >= 360, "only {checked} of 400 plans were feasible");
}

/// The recovered inputs (a, ω) integrated through the extended unicycle reproduce the flat
/// outputs (position error < 1e-6 m), at rest ends too.
#[test]
fn flatness_round_trip_through_the_model() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut checked = 0;
    for case in 0..40 {
        let start = random_state(&mut rng, case % 2 == 0);
        let goal = random_state(&mut rng, case % 3 == 0);
        let Ok(plan) = flat::plan(start, goal, 12.0, FlatOptions::default()) else {
            continue;
        };
        let reference = PathTrajectory::from_flat(plan.clone());
        let (times, states) = sim::open_loop_extended(&reference, 1e-3).unwrap();
        let worst = times
            .iter()
            .zip(&states)
            .map(|(&t, s)| {
                let [x, y, ..] = plan.flat_outputs(t);
                (s[0] - x).hypot(s[1] - y)
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "case {case}: open-loop drift {worst:e} m");
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} plans were feasible");
}

/// The recovered quantities equal the textbook formulas of the flat outputs, away from rest.
#[test]
fn recovered_state_matches_the_flatness_formulas() {
    let plan = flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
    assert_eq!(plan.basis(), Basis::Cubic);
    let reference = PathTrajectory::from_flat(plan.clone());
    for k in 0..=300 {
        let t = 15.0 * k as f64 / 300.0;
        let [_, _, xd, yd, xdd, ydd] = plan.flat_outputs(t);
        let s = reference.sample(t);
        let v = xd.hypot(yd);
        assert!((s.v - v).abs() < 1e-9);
        assert!((s.omega - (xd * ydd - yd * xdd) / (v * v)).abs() < 1e-9);
        assert!((s.a - (xd * xdd + yd * ydd) / v).abs() < 1e-9);
        assert!(wrap_angle(s.theta - yd.atan2(xd)).abs() < 1e-12);
        assert!((s.xdd - xdd).abs() < 1e-9 && (s.ydd - ydd).abs() < 1e-9);
    }
}

/// At a rest end the heading, ω and a are the limits of the formulas, not NaN: compare with
/// the formulas evaluated just inside.
#[test]
fn rest_ends_have_finite_limits() {
    let start = FlatState::new(0.0, 0.0, PI / 2.0, 0.0);
    let goal = FlatState::new(3.0, 1.0, 0.0, 0.0);
    let plan = flat::plan(start, goal, 8.0, FlatOptions::default()).unwrap();
    for (t, inside) in [(0.0, 1e-5), (8.0, 8.0 - 1e-5)] {
        let (end, near) = (plan.point(t), plan.point(inside));
        assert_eq!(end.ds_du, 0.0);
        assert!(end.dtheta_du.is_finite() && end.d2s_du2.is_finite() && end.d2theta_du2.is_finite());
        assert!((end.dtheta_du - near.dtheta_du).abs() < 1e-3, "ω limit at t={t}");
        assert!((end.d2s_du2 - near.d2s_du2).abs() < 1e-3, "a limit at t={t}");
        assert!(wrap_angle(end.theta - near.theta).abs() < 1e-3);
    }
    assert!(plan.point(0.0).d2s_du2 > 0.0, "speeds up from the start");
    assert!(plan.point(8.0).d2s_du2 < 0.0, "slows into the goal");
}

/// Westward at −π: no 2π jump, and ẋ, ẏ agree with V cos θ, V sin θ.
#[test]
fn westward_heading_is_continuous() {
    let start = FlatState::new(5.0, 0.0, -PI, 0.5);
    let goal = FlatState::new(0.0, 0.0, -PI, 0.5);
    let plan = flat::plan(start, goal, 12.0, FlatOptions::default()).unwrap();
    let mut previous = plan.heading(0.0);
    for k in 0..=1000 {
        let t = 12.0 * k as f64 / 1000.0;
        let p = plan.point(t);
        let [_, _, xd, yd, ..] = plan.flat_outputs(t);
        assert!((p.theta - previous).abs() < 1e-2, "jump at t={t}");
        assert!((p.theta + PI).abs() < 1e-9, "straight westward line keeps θ = −π");
        assert!((xd - p.ds_du * p.theta.cos()).abs() < 1e-9 && (yd - p.ds_du * p.theta.sin()).abs() < 1e-9);
        previous = p.theta;
    }
}

#[test]
fn cubic_refuses_a_rest_end_and_coinciding_rest_ends_are_infeasible() {
    let rest = FlatState::new(0.0, 0.0, 0.0, 0.0);
    let moving = FlatState::new(2.0, 0.0, 0.0, 1.0);
    let options = FlatOptions { basis: Some(Basis::Cubic), ..Default::default() };
    let err = flat::plan(rest, moving, 5.0, options).unwrap_err();
    assert_eq!(
        err.to_string(),
        "start.v=0.0 must be > 0 [m/s] with the cubic basis, which leaves the heading free at rest; use the quintic basis"
    );
    let err = flat::plan(rest, FlatState::new(0.0, 0.0, 1.0, 0.0), 5.0, FlatOptions::default()).unwrap_err();
    assert!(matches!(err, Error::Infeasible(_)), "{err}");
}

#[test]
fn bad_inputs_name_the_parameter() {
    let ok = FlatState::new(0.0, 0.0, 0.0, 1.0);
    let cases = [
        (FlatState { x: f64::NAN, ..ok }, ok, 5.0, "start.x=NaN must be finite"),
        (ok, FlatState { theta: f64::INFINITY, ..ok }, 5.0, "goal.theta=inf must be finite"),
        (ok, FlatState { v: -1.0, ..ok }, 5.0, "goal.v=-1.0 must be >= 0 [m/s]"),
        (ok, FlatState { x: 3.0, ..ok }, 0.0, "tf=0.0 must be > 0 [s]"),
        (ok, FlatState { x: 3.0, ..ok }, f64::NAN, "tf=NaN must be > 0 [s]"),
        // Overflow (the coefficients scale as 1/tf³) and underflow: refused, never NaN samples.
        (
            ok,
            FlatState { x: 3.0, ..ok },
            1e-300,
            "tf=1e-300 must be >= 1.732e-49 [s] for this start and goal (accelerations beyond 1e98 m/s^2)",
        ),
        (
            ok,
            FlatState { x: 3.0, ..ok },
            1e300,
            "tf=1e300 must be a time at which the plan is computable in double precision [s]",
        ),
    ];
    for (start, goal, tf, message) in cases {
        assert_eq!(flat::plan(start, goal, tf, FlatOptions::default()).unwrap_err().to_string(), message);
    }
}
