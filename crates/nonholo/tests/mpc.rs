//! The MPC's QP, solved in stages, gives the solution of the condensed problem, solved here
//! independently: in closed form where no bound is active, by a projected gradient on the dual
//! where bounds on V, ω and their rates are, and by Clarabel (a general interior-point solver)
//! at horizons up to 40, on seeded random problems, every one of them feasible (the previous
//! command clamped into the bounds).

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use nonholo::control::lqr::{error_dynamics, tracking_error};
use nonholo::control::mpc::{MpcSettings, MpcTracker};
use nonholo::control::{reference_at, Controller, SolverStatus};
use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::{PathTrajectory, Robot, Trajectory};
use rand::{rngs::StdRng, Rng, SeedableRng};

/// The condensed problem min ½zᵀHz + gᵀz, Cz ≤ d over z = (δu_0, …, δu_{N−1}), built from the
/// same model: e_{k+1} = Φ_{k+1}e0 + G_{k+1}z.
struct Condensed {
    h: DMatrix<f64>,
    g: DVector<f64>,
    c: DMatrix<f64>,
    d: DVector<f64>,
}

fn condensed(
    reference: &dyn Trajectory,
    t: f64,
    e0: Vector3<f64>,
    s: MpcSettings,
    robot: &Robot,
    previous: [f64; 2],
) -> Condensed {
    let (n, dt) = (s.horizon, s.period);
    let q = Matrix3::from_diagonal(&Vector3::from(s.q));
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    let mut g = DVector::zeros(2 * n);
    for k in 0..n {
        h[(2 * k, 2 * k)] = 2.0 * s.r[0];
        h[(2 * k + 1, 2 * k + 1)] = 2.0 * s.r[1];
    }
    let (mut big_g, mut phi) = (DMatrix::<f64>::zeros(3, 2 * n), Matrix3::identity());
    let (mut rows, mut bounds) = (Vec::new(), Vec::new());
    let limit = [robot.v_max, robot.omega_max];
    // The previous command counts as clamped into the bounds (the actuators' Robot::limit
    // brings it there at once): some command then meets every bound and rate.
    let mut before = [previous[0].clamp(-limit[0], limit[0]), previous[1].clamp(-limit[1], limit[1])];
    for k in 0..n {
        let r = reference_at(reference, t + k as f64 * dt);
        let (a, b) = error_dynamics(r.v, r.omega, dt);
        big_g = DMatrix::from_fn(3, 3, |i, j| a[(i, j)]) * big_g;
        big_g.view_mut((0, 2 * k), (3, 2)).copy_from(&DMatrix::from_fn(3, 2, |i, j| b[(i, j)]));
        phi = a * phi;
        let free = DVector::from_column_slice((phi * e0).as_slice());
        let q = DMatrix::from_fn(3, 3, |i, j| q[(i, j)]);
        h += 2.0 * big_g.transpose() * &q * &big_g;
        g += 2.0 * big_g.transpose() * &q * free;
        let ud = [r.v, r.omega];
        let rate = [robot.a_max * dt, robot.omega_dot_max * dt];
        for i in 0..2 {
            for sign in [1.0, -1.0] {
                if limit[i].is_finite() {
                    let mut row = DVector::zeros(2 * n);
                    row[2 * k + i] = sign;
                    rows.push(row);
                    bounds.push(limit[i] - sign * ud[i]);
                }
                if rate[i].is_finite() {
                    let mut row = DVector::zeros(2 * n);
                    row[2 * k + i] = sign;
                    if k > 0 {
                        row[2 * k + i - 2] = -sign;
                    }
                    rows.push(row);
                    bounds.push(rate[i] - sign * (ud[i] - before[i]));
                }
            }
        }
        before = ud;
    }
    let c = DMatrix::from_fn(rows.len(), 2 * n, |i, j| rows[i][j]);
    Condensed { h, g, c, d: DVector::from_vec(bounds) }
}

/// The minimizer: accelerated projected gradient on the dual, max over λ ≥ 0 of
/// −½(g + Cᵀλ)ᵀH⁻¹(g + Cᵀλ) − dᵀλ, z = −H⁻¹(g + Cᵀλ), then the KKT system solved exactly
/// on the active set it found (checked: multipliers ≥ 0, every row feasible).
fn solve(p: &Condensed) -> DVector<f64> {
    let h_inv = p.h.clone().try_inverse().expect("H is positive definite");
    let primal = |lambda: &DVector<f64>| -&h_inv * (&p.g + p.c.transpose() * lambda);
    if p.c.nrows() == 0 {
        return primal(&DVector::zeros(0));
    }
    let m = &p.c * &h_inv * p.c.transpose();
    let step = 1.0 / m.symmetric_eigenvalues().max();
    let (mut lambda, mut previous) = (DVector::zeros(p.c.nrows()), DVector::zeros(p.c.nrows()));
    for k in 0..200_000 {
        let momentum = k as f64 / (k as f64 + 3.0);
        let y = &lambda + (&lambda - &previous) * momentum;
        let gradient = &p.c * primal(&y) - &p.d;
        previous = lambda;
        lambda = (y + gradient * step).map(|v| v.max(0.0));
    }
    let z = primal(&lambda);
    let slack = &p.d - &p.c * &z;
    let active: Vec<usize> = (0..p.c.nrows()).filter(|&i| lambda[i] > 1e-9 || slack[i].abs() < 1e-7).collect();
    let (n, m) = (p.h.nrows(), active.len());
    let mut kkt = DMatrix::zeros(n + m, n + m);
    let mut rhs = DVector::zeros(n + m);
    kkt.view_mut((0, 0), (n, n)).copy_from(&p.h);
    rhs.rows_mut(0, n).copy_from(&(-&p.g));
    for (r, &i) in active.iter().enumerate() {
        for j in 0..n {
            kkt[(n + r, j)] = p.c[(i, j)];
            kkt[(j, n + r)] = p.c[(i, j)];
        }
        rhs[n + r] = p.d[i];
    }
    let Some(exact) = kkt.clone().lu().solve(&rhs) else { return z };
    let polished = exact.rows(0, n).into_owned();
    let multipliers_ok = exact.rows(n, m).iter().all(|&l| l >= -1e-9);
    let feasible = (&p.d - &p.c * &polished).iter().all(|&s| s >= -1e-9);
    if multipliers_ok && feasible {
        polished
    } else {
        z
    }
}

fn random_case(rng: &mut StdRng) -> (Arc<dyn Trajectory>, f64, [f64; 4]) {
    loop {
        let state = |rng: &mut StdRng| {
            FlatState::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), 0.6)
        };
        let (start, goal) = (state(rng), state(rng));
        if let Ok(plan) = flat::plan(start, goal, rng.random_range(10.0..20.0), FlatOptions::default()) {
            let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::from_flat(plan));
            let t = rng.random_range(0.0..5.0);
            let s = reference.sample(t);
            let off = [rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(-0.4..0.4)];
            return (reference, t, [s.x + off[0], s.y + off[1], s.theta + off[2], s.v]);
        }
    }
}

fn compare(robot: Robot, seed: u64, want_active: bool) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut active = 0;
    for case in 0..12 {
        let (reference, t, state) = random_case(&mut rng);
        let settings = MpcSettings { horizon: rng.random_range(2..6), period: 0.1, ..Default::default() };
        let mut mpc = MpcTracker::new(reference.clone(), settings, robot).unwrap();
        mpc.command(t, &state);
        let s = reference_at(reference.as_ref(), t);
        let e0 = tracking_error(&s, &state);
        let problem = condensed(reference.as_ref(), t, e0, settings, &robot, [state[3], s.omega]);
        let expected = solve(&problem);
        let plan = mpc.plan();
        assert_eq!(mpc.solver().unwrap().status, SolverStatus::Solved, "case {case}");
        assert!((&problem.d - &problem.c * &expected).min() > -1e-6, "case {case}: the reference solution is feasible");
        for k in 0..settings.horizon {
            for i in 0..2 {
                let (got, want) = (plan[k][i], expected[2 * k + i]);
                assert!((got - want).abs() < 1e-6, "case {case}, step {k}, input {i}: {got} vs {want}");
            }
        }
        let slack = &problem.d - &problem.c * &expected;
        active += slack.iter().any(|s| s.abs() < 1e-7) as usize;
    }
    assert_eq!(active > 0, want_active, "{active} of 12 cases had an active bound");
}

/// The condensed problem solved by Clarabel: the minimizer, or None where it finds none.
fn clarabel_solution(p: &Condensed) -> Option<DVector<f64>> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
    let upper = DMatrix::from_fn(p.h.nrows(), p.h.ncols(), |i, j| if i <= j { p.h[(i, j)] } else { 0.0 });
    let dense = |m: &DMatrix<f64>| {
        let rows: Vec<Vec<f64>> = (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect();
        CscMatrix::from(&rows)
    };
    let settings =
        DefaultSettingsBuilder::default().verbose(false).tol_gap_abs(1e-12).tol_gap_rel(1e-12).build().unwrap();
    let cones = [NonnegativeConeT(p.c.nrows())];
    let mut solver =
        DefaultSolver::new(&dense(&upper), p.g.as_slice(), &dense(&p.c), p.d.as_slice(), &cones, settings).unwrap();
    solver.solve();
    (solver.solution.status == SolverStatus::Solved).then(|| DVector::from_column_slice(&solver.solution.x))
}

#[test]
fn at_long_horizons_the_plan_is_the_one_clarabel_finds() {
    let tight = Robot { v_max: 0.9, omega_max: 0.8, a_max: 0.8, omega_dot_max: 2.0, ..Robot::default() };
    let mut rng = StdRng::seed_from_u64(3);
    let mut active = 0;
    for case in 0..30 {
        let (reference, t, state) = random_case(&mut rng);
        let horizon = rng.random_range(1..=40);
        let settings = MpcSettings { horizon, period: 0.05, ..Default::default() };
        let mut mpc = MpcTracker::new(reference.clone(), settings, tight).unwrap();
        mpc.command(t, &state);
        let s = reference_at(reference.as_ref(), t);
        let problem =
            condensed(reference.as_ref(), t, tracking_error(&s, &state), settings, &tight, [state[3], s.omega]);
        let expected = clarabel_solution(&problem).unwrap_or_else(|| panic!("case {case}: Clarabel found no solution"));
        assert_eq!(mpc.solver().unwrap().status, SolverStatus::Solved, "case {case}, horizon {horizon}");
        for (k, step) in mpc.plan().iter().enumerate() {
            for i in 0..2 {
                let (got, want) = (step[i], expected[2 * k + i]);
                assert!((got - want).abs() < 1e-6, "case {case}, horizon {horizon}, step {k}: {got} vs {want}");
            }
        }
        active += (&problem.d - &problem.c * &expected).iter().any(|s| s.abs() < 1e-7) as usize;
    }
    assert!(active >= 10, "{active} of 30 with an active bound");
}

#[test]
fn without_active_bounds_the_plan_is_the_least_squares_one() {
    let loose = Robot {
        v_max: 100.0,
        omega_max: 100.0,
        a_max: f64::INFINITY,
        omega_dot_max: f64::INFINITY,
        ..Robot::default()
    };
    compare(loose, 1, false);
}

#[test]
fn with_active_bounds_on_inputs_and_rates_the_plan_is_the_qps() {
    let tight = Robot { v_max: 0.9, omega_max: 0.8, a_max: 0.8, omega_dot_max: 2.0, ..Robot::default() };
    compare(tight, 2, true);
}

/// A reference at constant speed along a path.
fn along(path: impl nonholo::Path + 'static, speed: f64) -> Arc<dyn Trajectory> {
    let (u0, u1) = path.domain();
    let law = nonholo::PhaseProfile::new(vec![u0, u1], &[speed, speed]).unwrap();
    Arc::new(PathTrajectory::new(Arc::new(path), Arc::new(law)))
}

/// RMS and final distance to the reference [m] of an MPC run from `offset` (lateral [m],
/// heading [rad]) off the reference's start.
fn run(reference: &Arc<dyn Trajectory>, nonlinear: bool, offset: [f64; 2], robot: Robot) -> (f64, f64, usize) {
    use nonholo::sim::{closed_loop, ClosedLoopOptions};
    let settings = MpcSettings { horizon: 20, period: 0.05, nonlinear, ..Default::default() };
    let mut mpc = MpcTracker::new(reference.clone(), settings, robot).unwrap();
    let s0 = reference.sample(0.0);
    let (sin, cos) = s0.theta.sin_cos();
    let initial = [s0.x - offset[0] * sin, s0.y + offset[0] * cos, s0.theta + offset[1], 0.0];
    let options = ClosedLoopOptions { period: 0.05, duration: reference.duration(), ..Default::default() };
    let result = closed_loop(&mut mpc, initial, Some(reference.as_ref()), None, &options).unwrap();
    (result.metrics.rms_position_error, result.metrics.final_position_error, result.metrics.solver_failures)
}

#[test]
fn the_nonlinear_mpc_recovers_better_from_far_off_the_reference() {
    use nonholo::path::{CircularArc, Segment};
    let robot = Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, ..Robot::default() };
    let line = along(Segment::new(0.0, 0.0, 0.0, 12.0).unwrap(), 0.5);
    let circle = along(
        CircularArc::new([0.0, 0.0], 1.5, -std::f64::consts::FRAC_PI_2, 4.0 * std::f64::consts::PI).unwrap(),
        0.5,
    );
    for (name, reference) in [("line", &line), ("circle", &circle)] {
        for offset in [[0.5, std::f64::consts::FRAC_PI_2], [-0.5, -std::f64::consts::FRAC_PI_2], [0.5, 2.5]] {
            let (linear_rms, linear_end, linear_failures) = run(reference, false, offset, robot);
            let (rti_rms, rti_end, rti_failures) = run(reference, true, offset, robot);
            assert_eq!((linear_failures, rti_failures), (0, 0));
            assert!(rti_rms < linear_rms, "{name} from {offset:?}: RMS {rti_rms} (nonlinear) vs {linear_rms}");
            assert!(rti_end < 0.03 && linear_end < 0.05, "{name} from {offset:?}: ends {rti_end} and {linear_end} off");
        }
    }
}

/// Bounds over many orders of magnitude (from 0.01 to 1e6, rates as low as 0.01 per second),
/// weights from 1e-4 to 1e4, periods from 1 ms to 0.5 s and horizons from 1 to 40: every
/// tick's QP is solved, and the commands are within the robot's bounds and rates at every
/// step, linear and nonlinear.
#[test]
fn every_tick_is_solved_for_robots_of_any_scale() {
    use nonholo::path::Segment;
    use nonholo::sim::{closed_loop, ClosedLoopOptions};
    let line = along(Segment::new(0.0, 0.0, 0.0, 6.0).unwrap(), 0.5);
    let mut rng = StdRng::seed_from_u64(18);
    let scale = |rng: &mut StdRng, low: f64| 10f64.powf(rng.random_range(low..6.0));
    for case in 0..100 {
        let robot = Robot {
            v_max: scale(&mut rng, -0.3),
            omega_max: scale(&mut rng, -0.3),
            a_max: scale(&mut rng, -2.0),
            omega_dot_max: scale(&mut rng, -2.0),
            ..Robot::default()
        };
        let weight = |rng: &mut StdRng| 10f64.powf(rng.random_range(-4.0..4.0));
        let settings = MpcSettings {
            horizon: rng.random_range(1..=40),
            period: 10f64.powf(rng.random_range(-3.0..-0.3)),
            q: [weight(&mut rng), weight(&mut rng), weight(&mut rng)],
            r: [weight(&mut rng), weight(&mut rng)],
            nonlinear: case % 2 == 1,
            ..Default::default()
        };
        let mut mpc = MpcTracker::new(line.clone(), settings, robot).unwrap();
        let initial = [rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(-0.5..0.5), 0.5];
        let options = ClosedLoopOptions { period: settings.period, duration: 3.0, ..Default::default() };
        let run = closed_loop(&mut mpc, initial, Some(line.as_ref()), None, &options).unwrap();
        assert_eq!(run.metrics.solver_failures, 0, "case {case}: {robot:?}, {settings:?}");
        let mut previous = [initial[3], 0.0];
        for step in &run.steps {
            let [v, omega] = step.command;
            assert!(v.abs() <= robot.v_max && omega.abs() <= robot.omega_max, "case {case}: {step:?}");
            let [dv, domega] = [(v - previous[0]).abs(), (omega - previous[1]).abs()];
            let slack = 1.0 + 1e-9;
            assert!(dv <= robot.a_max * settings.period * slack + 1e-12, "case {case}: ΔV {dv} at t={}", step.t);
            assert!(
                domega <= robot.omega_dot_max * settings.period * slack + 1e-12,
                "case {case}: Δω {domega} at t={}",
                step.t
            );
            previous = step.command;
        }
    }
}

/// A tick's time [s] and measured state.
type Tick = (f64, [f64; 4]);

/// Ticks 0.05 s apart along the lecture's plan, from states off it.
fn lecture_ticks() -> (Arc<dyn Trajectory>, Vec<Tick>) {
    let plan = flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
    let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::from_flat(plan));
    let ticks = (0..120)
        .map(|k| {
            let t = 0.05 * k as f64;
            let s = reference.sample(t);
            let off = [0.02 * (k % 7) as f64, -0.03 * (k % 5) as f64, 0.1 * (k % 3) as f64 - 0.1];
            (t, [s.x + off[0], s.y + off[1], s.theta + off[2], s.v])
        })
        .collect();
    (reference, ticks)
}

const SUITE_ROBOT: Robot =
    Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, drive: None, radius: 0.2 };

/// A tick stopped by its iteration cap applies the plan its iterations reached: the same
/// iterations as an uncapped tick's, so from the cap that solves it on, the very same command;
/// below it, a command that comes closer to the solved one as the cap grows.
#[test]
fn a_tick_stopped_by_its_cap_applies_the_plan_it_reached() {
    let (reference, ticks) = lecture_ticks();
    let mpc = |max_iterations| {
        let settings = MpcSettings { horizon: 20, max_iterations, ..Default::default() };
        MpcTracker::new(reference.clone(), settings, SUITE_ROBOT).unwrap()
    };
    // Per cap, the largest distance of a capped command to the solved one over the ticks.
    let mut worst = [0.0f64; 8];
    for (t, state) in &ticks {
        let mut uncapped = mpc(100);
        let solved = uncapped.command(*t, state);
        let needed = uncapped.solver().unwrap().iterations;
        for cap in 1..=needed + 1 {
            // A fresh tracker per tick: the same previous command, the same QP.
            let mut capped = mpc(cap);
            let command = capped.command(*t, state);
            let tick = capped.solver().unwrap();
            if cap >= needed {
                assert_eq!((tick.status, tick.iterations, command), (SolverStatus::Solved, needed, solved), "t={t}");
                continue;
            }
            assert_eq!((tick.status, tick.iterations), (SolverStatus::MaxIterations, cap), "t={t}");
            // Its command is its plan's first input, within the robot.
            let s = reference.sample(*t);
            let du = capped.plan()[0];
            let limited = SUITE_ROBOT.limit([s.v + du[0], s.omega + du[1]], [state[3], s.omega], 0.05);
            assert_eq!(command, limited, "cap {cap}, t={t}");
            if cap <= worst.len() {
                let distance = (command[0] - solved[0]).abs().max((command[1] - solved[1]).abs());
                worst[cap - 1] = worst[cap - 1].max(distance);
            }
        }
    }
    // Interior-point iterates approach the optimum, not monotonically per iteration: every
    // second cap, the worst command is closer.
    for cap in 2..worst.len() {
        assert!(worst[cap] < worst[cap - 2], "worst distance by cap: {worst:?}");
    }
}

/// In closed loop, 5 iterations a tick at horizon 20 track the lecture's plan from an offset
/// start within 5 % of the RMS error of an unlimited budget, though most ticks stop at the cap.
#[test]
fn a_small_iteration_cap_tracks_about_as_well_as_an_unlimited_one() {
    use nonholo::sim::{closed_loop, ClosedLoopOptions};
    let (reference, ticks) = lecture_ticks();
    let options = ClosedLoopOptions { period: 0.05, duration: reference.duration(), ..Default::default() };
    let rms = |max_iterations| {
        let settings = MpcSettings { horizon: 20, max_iterations, ..Default::default() };
        let mut mpc = MpcTracker::new(reference.clone(), settings, SUITE_ROBOT).unwrap();
        let run = closed_loop(&mut mpc, ticks[5].1, Some(reference.as_ref()), None, &options).unwrap();
        (run.metrics.rms_position_error, run.metrics.solver_failures, run.steps.len())
    };
    let (unlimited, none, _) = rms(100);
    let (capped, failures, steps) = rms(5);
    assert_eq!(none, 0);
    assert!(failures > steps / 2, "{failures} of {steps} ticks stopped at the cap");
    assert!(capped < 1.05 * unlimited, "RMS {capped} m at 5 iterations against {unlimited} m");
}

#[test]
fn every_tick_out_of_budget_is_counted_by_the_closed_loop_and_stays_within_the_robot() {
    use nonholo::sim::{closed_loop, ClosedLoopOptions};
    let (reference, ticks) = lecture_ticks();
    let options = ClosedLoopOptions { period: 0.05, duration: 3.0, ..Default::default() };
    let budgets = [(1, f64::INFINITY, SolverStatus::MaxIterations), (100, 1e-12, SolverStatus::MaxTime)];
    for (max_iterations, time_limit, status) in budgets {
        let settings = MpcSettings { horizon: 20, max_iterations, time_limit, ..Default::default() };
        let mut mpc = MpcTracker::new(reference.clone(), settings, SUITE_ROBOT).unwrap();
        let run = closed_loop(&mut mpc, ticks[3].1, Some(reference.as_ref()), None, &options).unwrap();
        assert_eq!(run.metrics.solver_failures, run.steps.len());
        assert!(run.steps.iter().all(|step| step.solver_failed() && step.solver.unwrap().status == status));
        for step in &run.steps {
            assert!(step.command[0].abs() <= SUITE_ROBOT.v_max && step.command[1].abs() <= SUITE_ROBOT.omega_max);
        }
    }
}

#[test]
fn a_budget_that_allows_no_tick_is_refused_by_name() {
    let (reference, _) = lecture_ticks();
    let refused =
        |settings: MpcSettings| MpcTracker::new(reference.clone(), settings, SUITE_ROBOT).err().unwrap().to_string();
    let d = MpcSettings::default();
    assert_eq!(refused(MpcSettings { max_iterations: 0, ..d }), "max_iterations=0 must be >= 1 [iterations]");
    for (time_limit, shown) in [(0.0, "0.0"), (-1.0, "-1.0"), (f64::NAN, "NaN")] {
        assert!(
            refused(MpcSettings { time_limit, ..d }).starts_with(&format!("time_limit={shown} must be")),
            "{}",
            refused(MpcSettings { time_limit, ..d })
        );
    }
}

#[test]
fn an_mpc_that_hands_over_to_parking_reports_its_qp_only_while_it_tracks() {
    use nonholo::control::{AicardiGains, Mode, PostureRegulator, TrackThenPark};
    use nonholo::sim::{closed_loop, ClosedLoopOptions};
    use nonholo::Pose;
    let (reference, ticks) = lecture_ticks();
    let end = reference.sample(reference.duration());
    let goal = Pose::new(end.x, end.y, end.theta);
    let mpc = MpcTracker::new(reference.clone(), MpcSettings::default(), SUITE_ROBOT).unwrap();
    let park = PostureRegulator::new(goal, AicardiGains::default(), SUITE_ROBOT).unwrap();
    let mut switch = TrackThenPark::new(Box::new(mpc), park, reference.duration(), 0.5, 0.0, [0.02, 0.05]).unwrap();
    let options = ClosedLoopOptions { period: 0.05, duration: reference.duration() + 10.0, ..Default::default() };
    let run = closed_loop(&mut switch, ticks[0].1, Some(reference.as_ref()), Some(goal), &options).unwrap();
    let parking = run.steps.iter().filter(|step| step.mode != Mode::Track).count();
    assert!(parking > 20, "{parking} periods parking");
    for step in &run.steps {
        match step.mode {
            Mode::Track => assert!(step.solver.is_some_and(|tick| tick.solved()), "{step:?}"),
            _ => assert_eq!(step.solver, None, "{step:?}"),
        }
    }
    assert_eq!(run.metrics.solver_failures, 0);
}
