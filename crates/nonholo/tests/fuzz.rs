//! Property-based fuzzing of the core's public functions (proptest): on hostile numbers (NaN,
//! ±inf, ±0, subnormals, 1e±300) each call returns a finite result or an `Error`, and never
//! panics. The seed is fixed (CI runs the same cases each time) unless PROPTEST_RNG_SEED says
//! otherwise; `PROPTEST_CASES=100000 cargo test -p nonholo --test fuzz` runs it longer.

use std::f64::consts::PI;
use std::sync::Arc;

use nonholo::control::*;
use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::plan::{astar, Occupancy, OccupancyGrid};
use nonholo::sim::{closed_loop, ClosedLoopOptions, Noise};
use nonholo::timing::{time_optimal, OptimalOptions};
use nonholo::{DiffDrive, PathTrajectory, Pose, Robot, Trajectory};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// The default configuration (PROPTEST_CASES and the rest from the environment) with a fixed
/// seed unless PROPTEST_RNG_SEED is set.
fn config() -> ProptestConfig {
    let mut config = ProptestConfig::default();
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = RngSeed::Fixed(20_261_221);
    }
    config
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        proptest::num::f64::ANY,
        prop::sample::select(vec![
            0.0,
            -0.0,
            5e-324,
            1e-300,
            1e-100,
            0.5,
            1.0,
            1e100,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NAN
        ]),
        -10.0..10.0f64,
    ]
}

fn bound() -> impl Strategy<Value = f64> {
    prop_oneof![prop::sample::select(vec![1e-300, 1e-100, 1e-3, 1e100, 1e300, f64::INFINITY, 0.0, -1.0]), 0.01..50.0f64]
}

fn lecture() -> Arc<dyn Trajectory> {
    let plan = flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
    Arc::new(PathTrajectory::from_flat(plan))
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// A sample's fields are finite, but for the curvature where the path is at rest: there it is
/// infinite if the heading turns (κ ~ s^(-1/2) from a rest start), never NaN.
fn sample_finite(s: &nonholo::Sample) -> bool {
    let at_rest_curvature = |k: f64| if s.v == 0.0 { !k.is_nan() } else { k.is_finite() };
    let others = [s.t, s.x, s.y, s.theta, s.v, s.omega, s.a, s.omega_dot, s.xd, s.yd, s.xdd, s.ydd];
    finite(&others) && at_rest_curvature(s.kappa) && at_rest_curvature(s.dkappa_ds)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn flat_plans_are_finite_or_refused(s in prop::array::uniform4(wild()), g in prop::array::uniform4(wild()), tf in wild()) {
        let (start, goal) = (FlatState::new(s[0], s[1], s[2], s[3]), FlatState::new(g[0], g[1], g[2], g[3]));
        if let Ok(plan) = flat::plan(start, goal, tf, FlatOptions::default()) {
            let reference = PathTrajectory::from_flat(plan);
            for k in 0..=20 {
                let sample = reference.sample(reference.duration() * f64::from(k) / 20.0);
                prop_assert!(sample_finite(&sample), "{:?}", sample);
            }
        }
    }

    #[test]
    fn the_robot_limits_any_finite_command(b in prop::array::uniform4(bound()), wheels in prop::option::of(prop::array::uniform3(bound())),
                                          command in prop::array::uniform2(-1e300..1e300f64), previous in prop::array::uniform2(-10.0..10.0f64),
                                          dt in 1e-4..1.0f64) {
        let drive = wheels.and_then(|w| DiffDrive::new(w[0], w[1], w[2]).ok());
        let robot = Robot { v_max: b[0], omega_max: b[1], a_max: b[2], omega_dot_max: b[3], drive, ..Robot::default() };
        if robot.validate().is_ok() {
            let limited = robot.limit(command, robot.saturate(previous), dt);
            prop_assert!(finite(&limited) && robot.admits(limited, 1e-9), "{:?} -> {:?}", command, limited);
        }
    }

    #[test]
    fn every_controller_gives_finite_commands_within_its_robot(gains in prop::array::uniform3(bound()),
                                                               state in prop::array::uniform4(-20.0..20.0f64),
                                                               t in -5.0..40.0f64) {
        let reference = lecture();
        let robot = Robot::default();
        let r = || reference.clone();
        let [a, b, c] = gains;
        let built: Vec<nonholo::Result<Box<dyn Controller>>> = vec![
            FlatnessTracker::new(r(), FlatnessGains { kpx: a, kdx: b, kpy: c, kdy: a }, robot).map(|x| Box::new(x) as _),
            PurePursuit::new(r(), PursuitSettings { lookahead: a, lookahead_time: b, kv: c }, robot).map(|x| Box::new(x) as _),
            LqrTracker::new(r(), LqrWeights { q: [a, b, c], r: [b, c], period: 0.05 }, robot).map(|x| Box::new(x) as _),
            KanayamaTracker::new(r(), KanayamaGains { kx: a, ky: b, ktheta: c }, robot).map(|x| Box::new(x) as _),
            PostureRegulator::new(Pose::new(5.0, 5.0, -PI / 2.0), AicardiGains { k1: a, k2: b, k3: c }, robot)
                .map(|x| Box::new(x) as _),
        ];
        for mut controller in built.into_iter().flatten() {
            let command = controller.command(t, &state);
            prop_assert!(finite(&command) && robot.admits(command, 1e-9), "{:?}", command);
        }
    }

    #[test]
    fn time_optimal_laws_are_finite_or_refused(b in prop::array::uniform4(bound()), v_start in wild(), v_end in wild()) {
        let robot = Robot { v_max: b[0], omega_max: b[1], a_max: b[2], omega_dot_max: b[3], ..Robot::default() };
        let plan = flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
        let path = PathTrajectory::from_flat(plan).path().clone();
        let options = OptimalOptions { grid: 100, ..Default::default() };
        if let Ok(result) = time_optimal(path.as_ref(), &robot, v_start, v_end, options) {
            let reference = PathTrajectory::new(path, Arc::new(result.law));
            prop_assert!(reference.duration().is_finite() && reference.duration() > 0.0);
            for k in 0..=20 {
                prop_assert!(sample_finite(&reference.sample(reference.duration() * f64::from(k) / 20.0)));
            }
        }
    }

    #[test]
    fn grids_inflate_and_plan_or_refuse(w in 1usize..30, h in 1usize..30, resolution in wild(), origin in prop::array::uniform3(wild()),
                                        seed in any::<u64>(), radius in wild(), ends in prop::array::uniform4(wild())) {
        let cells: Vec<Occupancy> = (0..w * h)
            .map(|k| match (seed.rotate_left(k as u32 % 64) ^ k as u64) % 7 { 0 => Occupancy::Occupied, 1 => Occupancy::Unknown, _ => Occupancy::Free })
            .collect();
        if let Ok(grid) = OccupancyGrid::new(w, h, resolution, Pose::new(origin[0], origin[1], origin[2]), cells) {
            if let Ok(inflated) = grid.inflated(radius) {
                prop_assert_eq!(inflated.cells().len(), w * h);
            }
            if let Ok(path) = astar(&grid, [ends[0], ends[1]], [ends[2], ends[3]]) {
                prop_assert!(path.cost_cells.is_finite() && !path.cells.is_empty());
            }
        }
    }

    #[test]
    fn short_closed_loops_are_finite_or_refused(period in wild(), duration in prop_oneof![0.0..2.0f64, wild()],
                                               noise in prop::array::uniform2(wild()), delay in 0usize..5, seed in any::<u64>()) {
        let reference = lecture();
        let mut tracker = KanayamaTracker::new(reference.clone(), KanayamaGains::default(), Robot::default()).unwrap();
        let options = ClosedLoopOptions { period, duration, noise: Noise { input: noise, ..Noise::default() }, delay, seed, stop_at_goal: None, record: true };
        if let Ok(run) = closed_loop(&mut tracker, [0.0, 0.0, -PI / 2.0, 0.5], Some(reference.as_ref()), None, &options) {
            prop_assert!(run.steps.iter().all(|s| finite(&s.state) && finite(&s.command)));
        }
    }
}
