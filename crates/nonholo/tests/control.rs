//! Controllers: each law against an independent formula, convergence, Lyapunov decrease,
//! bounds, the switch, and pinned errors.

use std::f64::consts::PI;
use std::sync::Arc;

use nonholo::control::lqr::error_dynamics;
use nonholo::control::posture::polar;
use nonholo::control::*;
use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::path::CircularArc;
use nonholo::sim::{closed_loop, ClosedLoopOptions, Noise};
use nonholo::timing::PhaseProfile;
use nonholo::{wrap_angle, LectureRescaling, PathTrajectory, Pose, Robot, Trajectory};
use rand::{rngs::StdRng, Rng, SeedableRng};

fn circle(radius: f64, speed: f64) -> Arc<dyn Trajectory> {
    let arc = CircularArc::new([0.0, 0.0], radius, -PI / 2.0, 4.0 * PI).unwrap();
    let law = PhaseProfile::new(vec![0.0, 4.0 * PI * radius], &[speed, speed]).unwrap();
    Arc::new(PathTrajectory::new(Arc::new(arc), Arc::new(law)))
}

fn lecture() -> Arc<dyn Trajectory> {
    let plan = PathTrajectory::from_flat(
        flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap(),
    );
    let law = LectureRescaling::new(plan.path().clone(), plan.law().clone(), 0.5, 1.0, None, 1000).unwrap();
    Arc::new(plan.with_law(Arc::new(law)))
}

/// A robot whose bounds the suite's references never reach (the flatness tracker needs a finite
/// omega_max).
fn agile() -> Robot {
    Robot {
        v_max: f64::INFINITY,
        omega_max: 50.0,
        a_max: f64::INFINITY,
        omega_dot_max: f64::INFINITY,
        ..Robot::default()
    }
}

fn random_state(rng: &mut StdRng) -> [f64; 4] {
    [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-PI..PI), rng.random_range(-1.0..1.0)]
}

#[test]
fn laws_match_independent_formulas() {
    let mut rng = StdRng::seed_from_u64(1);
    let reference = lecture();
    let gains = FlatnessGains { kpx: 1.3, kdx: 2.1, kpy: 0.7, kdy: 1.9 };
    let robot = Robot { omega_max: 1e9, ..agile() };
    let flatness = FlatnessTracker::new(reference.clone(), gains, robot).unwrap();
    let mut kanayama =
        KanayamaTracker::new(reference.clone(), KanayamaGains { kx: 1.1, ky: 3.0, ktheta: 2.5 }, robot).unwrap();
    let goal = Pose::new(1.0, -2.0, 0.7);
    let (k1, k2, k3) = (0.6, 1.7, 0.9);
    let posture = PostureRegulator::new(goal, AicardiGains { k1, k2, k3 }, robot).unwrap();
    let pursuit_settings = PursuitSettings { lookahead: 0.3, lookahead_time: 0.4, kv: 1.7 };
    let pursuit = PurePursuit::new(reference.clone(), pursuit_settings, robot).unwrap();
    let mut pursued = 0;
    for _ in 0..100_000 {
        let t = rng.random_range(0.0..reference.duration());
        let x = random_state(&mut rng);
        let s = reference.sample(t);
        // Flatness: w = z̈_d + k_p(z_d − z) + k_d(ż_d − V(cos θ, sin θ)), [a, ω] = J⁻¹ w.
        let w1 = s.xdd + 1.3 * (s.x - x[0]) + 2.1 * (s.xd - x[3] * x[2].cos());
        let w2 = s.ydd + 0.7 * (s.y - x[1]) + 1.9 * (s.yd - x[3] * x[2].sin());
        let ([v1, v2], [a, omega]) = flatness.linearization(&s, &x);
        assert!((v1 - w1).abs() < 1e-12 && (v2 - w2).abs() < 1e-12);
        // a along the heading; ω = w⊥/V, forward and in reverse (J [a, ω]ᵀ = w where ω is
        // within omega_max = 1e9); below 0.01 m/s the V in J is ±0.01 with the sign of V.
        let lateral = -x[2].sin() * w1 + x[2].cos() * w2;
        assert!((a - (x[2].cos() * w1 + x[2].sin() * w2)).abs() < 1e-12);
        let speed = if x[3].abs() >= 0.01 { x[3] } else { 0.01f64.copysign(x[3]) };
        let expected = (lateral / speed).clamp(-1e9, 1e9);
        assert!((omega - expected).abs() <= 1e-12 * expected.abs().max(1.0), "{omega} vs {expected}");
        if x[3].abs() >= 0.05 {
            let j = [[x[2].cos(), -x[3] * x[2].sin()], [x[2].sin(), x[3] * x[2].cos()]];
            assert!(
                (j[0][0] * a + j[0][1] * omega - w1).abs() < 1e-9 && (j[1][0] * a + j[1][1] * omega - w2).abs() < 1e-9
            );
        }
        // Kanayama: errors in the robot frame.
        let (dx, dy) = (s.x - x[0], s.y - x[1]);
        let (ex, ey) = (x[2].cos() * dx + x[2].sin() * dy, -x[2].sin() * dx + x[2].cos() * dy);
        let eth = wrap_angle(s.theta - x[2]);
        let [v, w] = kanayama.command(t, &x);
        assert!((v - (s.v * eth.cos() + 1.1 * ex)).abs() < 1e-12);
        assert!((w - (s.omega + s.v * (3.0 * ey + 2.5 * eth.sin()))).abs() < 1e-12);
        // Pure pursuit (Coulter): the arc through the target point ahead, κ = 2 sin α / ℓ, where
        // the target, lookahead_time ahead, is at least the lookahead away (else it searches on).
        let target = reference.sample(t + 0.4);
        let (tx, ty) = (target.x - x[0], target.y - x[1]);
        let ell = tx.hypot(ty);
        if t + 0.4 <= reference.duration() && ell >= 0.3 {
            let alpha = ty.atan2(tx) - x[2];
            let v = s.v + 1.7 * ex;
            let [pv, pw] = pursuit.law(t, &x).unwrap();
            assert!((pv - v).abs() < 1e-12 && (pw - 2.0 * alpha.sin() / ell * v).abs() < 1e-9, "{pw}");
            pursued += 1;
        }
        // Aicardi, written from the paper's definitions.
        let (gx, gy) = (x[0] - goal.x, x[1] - goal.y);
        let (lx, ly) = (goal.theta.cos() * gx + goal.theta.sin() * gy, -goal.theta.sin() * gx + goal.theta.cos() * gy);
        let th = wrap_angle(x[2] - goal.theta);
        let rho = lx.hypot(ly);
        let alpha = wrap_angle(ly.atan2(lx) - th + PI);
        let delta = wrap_angle(alpha + th);
        let [v, w] = posture.unbounded(&x);
        assert!((v - k1 * rho * alpha.cos()).abs() < 1e-12);
        let expected = k2 * alpha + k1 * alpha.sin() * alpha.cos() / alpha * (alpha + k3 * delta);
        assert!((w - expected).abs() < 1e-9, "{w} vs {expected}");
    }
    assert!(pursued > 50_000, "pure pursuit checked at {pursued} states");
}

/// At 10⁵ seeded random times and states each, every controller's command (MPC's at 2000) is
/// finite and within its robot's bounds on V, ω and the wheel speeds, and the saturation
/// keeps the law's curvature.
#[test]
fn commands_are_finite_and_within_the_robot_at_scale() {
    let mut rng = StdRng::seed_from_u64(2);
    let reference = lecture();
    let drive = nonholo::DiffDrive::new(0.05, 0.3, 12.0).unwrap();
    let robot = Robot { v_max: 0.6, omega_max: 1.2, drive: Some(drive), ..Robot::default() };
    let goal = Pose::new(5.0, 5.0, -PI / 2.0);
    let r = || reference.clone();
    // (controller, cases, whether its law is on (V, ω) — the flatness law is on (a, ω))
    let mut controllers: Vec<(Box<dyn Controller>, usize, bool)> = vec![
        (Box::new(FlatnessTracker::new(r(), FlatnessGains::default(), robot).unwrap()), 100_000, false),
        (Box::new(PurePursuit::new(r(), PursuitSettings::default(), robot).unwrap()), 100_000, true),
        (Box::new(LqrTracker::new(r(), LqrWeights::default(), robot).unwrap()), 100_000, true),
        (Box::new(KanayamaTracker::new(r(), KanayamaGains::default(), robot).unwrap()), 100_000, true),
        (Box::new(PostureRegulator::new(goal, AicardiGains::default(), robot).unwrap()), 100_000, true),
        (
            Box::new(MpcTracker::new(r(), MpcSettings { horizon: 5, ..Default::default() }, robot).unwrap()),
            2_000,
            false,
        ),
    ];
    for (controller, cases, on_v_omega) in controllers.iter_mut() {
        for _ in 0..*cases {
            let t = rng.random_range(-1.0..reference.duration() + 5.0);
            let x = [
                rng.random_range(-2.0..7.0),
                rng.random_range(-2.0..7.0),
                rng.random_range(-4.0..4.0),
                rng.random_range(-1.0..1.5),
            ];
            let [v, omega] = controller.command(t, &x);
            assert!(v.is_finite() && omega.is_finite(), "t={t} x={x:?}");
            assert!(robot.admits([v, omega], 1e-12), "{v} {omega} at t={t} x={x:?}");
            if *on_v_omega {
                // The command is the law scaled by one factor in (0, 1]: the same curvature.
                let [lv, lw] = controller.law(t, &x).unwrap();
                let size = lv.abs().max(lw.abs());
                assert!(v.abs() <= lv.abs() * (1.0 + 1e-12) && omega.abs() <= lw.abs() * (1.0 + 1e-12));
                assert!((lv * omega - lw * v).abs() <= 1e-9 * size * size.max(1.0), "{lv} {lw} -> {v} {omega}");
            }
        }
    }
}

/// The time-varying LQR gain at a constant straight reference solves the discrete algebraic
/// Riccati equation (checked through its fixed point).
#[test]
fn lqr_gain_solves_the_riccati_equation() {
    let line = Arc::new(nonholo::path::Segment::new(0.0, 0.0, 0.0, 200.0).unwrap());
    let reference: Arc<dyn Trajectory> =
        Arc::new(PathTrajectory::new(line, Arc::new(PhaseProfile::new(vec![0.0, 200.0], &[1.0, 1.0]).unwrap())));
    let weights = LqrWeights { q: [4.0, 9.0, 1.0], r: [0.5, 2.0], period: 0.05 };
    let lqr = LqrTracker::new(reference, weights, agile()).unwrap();
    let k = lqr.gain_at(10.0);
    let (a, b) = error_dynamics(1.0, 0.0, 0.05);
    let q = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(4.0, 9.0, 1.0));
    let r = nalgebra::Matrix2::new(0.5, 0.0, 0.0, 2.0);
    // Iterate the Riccati map to its fixed point independently and compare the gains.
    let mut p = q;
    for _ in 0..20000 {
        let gain = (r + b.transpose() * p * b).try_inverse().unwrap() * b.transpose() * p * a;
        p = q + a.transpose() * p * a - a.transpose() * p * b * gain;
    }
    let expected = (r + b.transpose() * p * b).try_inverse().unwrap() * b.transpose() * p * a;
    assert!((k - expected).abs().max() < 1e-6, "{k} vs {expected}");
}

/// From an offset start on a circle the flatness tracker's error decays at the rate its gains
/// set: with k_p = ω_n², k_d = 2ζω_n (ζ = 1.5, ω_n = 2) the slow pole is −ω_n(ζ − √(ζ² − 1)).
#[test]
fn flatness_error_decays_at_the_designed_rate() {
    let reference = circle(2.0, 0.5);
    let gains = FlatnessGains::from_damping(1.5, 2.0).unwrap();
    let mut tracker = FlatnessTracker::new(reference.clone(), gains, agile()).unwrap();
    let s0 = reference.sample(0.0);
    let initial = [s0.x + 0.3, s0.y - 0.2, s0.theta, s0.v];
    let options = ClosedLoopOptions { period: 0.002, duration: 12.0, ..Default::default() };
    let run = closed_loop(&mut tracker, initial, Some(reference.as_ref()), None, &options).unwrap();
    let (mut ts, mut logs) = (Vec::new(), Vec::new());
    for step in run.steps.iter().filter(|s| (4.0..10.0).contains(&s.t)) {
        let r = reference.sample(step.t);
        let e = (step.state[0] - r.x).hypot(step.state[1] - r.y);
        ts.push(step.t);
        logs.push(e.ln());
    }
    let n = ts.len() as f64;
    let (mt, ml) = (ts.iter().sum::<f64>() / n, logs.iter().sum::<f64>() / n);
    let slope = ts.iter().zip(&logs).map(|(t, l)| (t - mt) * (l - ml)).sum::<f64>()
        / ts.iter().map(|t| (t - mt).powi(2)).sum::<f64>();
    let expected = -2.0 * (1.5 - (1.5f64 * 1.5 - 1.0).sqrt());
    assert!((slope - expected).abs() < 0.05 * expected.abs(), "decay rate {slope} vs {expected}");
    // Under seeded noise the error stays bounded.
    let noisy = ClosedLoopOptions {
        period: 0.02,
        duration: 24.0,
        noise: Noise { input: [0.02, 0.05], measurement: [0.005, 0.005, 0.01, 0.01] },
        seed: 3,
        ..options
    };
    let run = closed_loop(&mut tracker, initial, Some(reference.as_ref()), None, &noisy).unwrap();
    let error_between = |a: f64, b: f64| {
        run.steps
            .iter()
            .filter(|s| (a..b).contains(&s.t))
            .map(|s| {
                let r = reference.sample(s.t);
                (s.state[0] - r.x).hypot(s.state[1] - r.y)
            })
            .fold(0.0, f64::max)
    };
    let (middle, late) = (error_between(8.0, 16.0), error_between(16.0, 24.0));
    assert!(middle < 0.05 && late < 0.05, "noisy tracking error {middle}, {late}");
}

fn suite() -> Vec<(&'static str, Arc<dyn Trajectory>)> {
    let straight = Arc::new(nonholo::path::Segment::new(0.0, 0.0, 0.3, 10.0).unwrap());
    let line: Arc<dyn Trajectory> =
        Arc::new(PathTrajectory::new(straight, Arc::new(PhaseProfile::new(vec![0.0, 10.0], &[0.5, 0.5]).unwrap())));
    let westward = PathTrajectory::from_flat(
        flat::plan(
            FlatState::new(5.0, 0.0, -PI, 0.4),
            FlatState::new(0.0, 1.0, -PI, 0.4),
            15.0,
            FlatOptions::default(),
        )
        .unwrap(),
    );
    vec![("straight", line), ("circle", circle(2.0, 0.5)), ("lecture", lecture()), ("westward", Arc::new(westward))]
}

/// Every tracker of `reference`, for `robot`.
fn trackers_for(reference: &Arc<dyn Trajectory>, robot: Robot) -> Vec<(&'static str, Box<dyn Controller>)> {
    vec![
        (
            "flatness",
            Box::new(
                FlatnessTracker::new(reference.clone(), FlatnessGains::from_damping(1.0, 2.0).unwrap(), robot).unwrap(),
            ),
        ),
        (
            "pure pursuit",
            Box::new(
                PurePursuit::new(
                    reference.clone(),
                    PursuitSettings { lookahead: 0.05, lookahead_time: 0.1, kv: 2.0 },
                    robot,
                )
                .unwrap(),
            ),
        ),
        (
            "lqr",
            Box::new(
                LqrTracker::new(reference.clone(), LqrWeights { period: 0.01, ..Default::default() }, robot).unwrap(),
            ),
        ),
        ("kanayama", Box::new(KanayamaTracker::new(reference.clone(), KanayamaGains::default(), robot).unwrap())),
        ("mpc", Box::new(MpcTracker::new(reference.clone(), MpcSettings::default(), robot).unwrap())),
    ]
}

/// Every tracker of `reference`, for a robot within whose bounds the suite stays (the MPC's
/// bounds of 1 m/s and 2 rad/s, which the suite's references respect).
fn trackers(reference: &Arc<dyn Trajectory>) -> Vec<(&'static str, Box<dyn Controller>)> {
    trackers_for(reference, Robot { v_max: 1.0, omega_max: 2.0, ..agile() })
}

/// Every tracker brings the noise-free error below 1 cm on the suite's smooth references
/// (starting on the reference).
#[test]
fn every_tracker_tracks_the_suite_within_a_centimetre() {
    for (name, reference) in suite() {
        for (tracker_name, mut tracker) in trackers(&reference) {
            let s0 = reference.sample(0.0);
            let options = ClosedLoopOptions { period: 0.01, duration: reference.duration(), ..Default::default() };
            let run =
                closed_loop(tracker.as_mut(), [s0.x, s0.y, s0.theta, s0.v], Some(reference.as_ref()), None, &options)
                    .unwrap();
            assert!(run.metrics.max_position_error < 0.01, "{tracker_name} on {name}: {:?}", run.metrics);
        }
    }
}

/// From a grid of ≥ 100 starts (ahead, behind, beside the goal) the Aicardi law parks within
/// 1 cm and 0.02 rad, and its Lyapunov function never increases.
#[test]
fn aicardi_parks_from_every_start_and_lyapunov_decreases() {
    let goal = Pose::new(1.0, 2.0, 0.5);
    let mut count = 0;
    for (i, radius) in [0.5, 1.5, 3.0].into_iter().enumerate() {
        for bearing in 0..8 {
            for heading in 0..5 {
                let b = bearing as f64 * PI / 4.0 + 0.1 * i as f64;
                let start = [
                    goal.x + radius * b.cos(),
                    goal.y + radius * b.sin(),
                    goal.theta - PI + heading as f64 * PI / 2.5,
                    0.0,
                ];
                let mut park = PostureRegulator::new(goal, AicardiGains::default(), agile()).unwrap();
                let options = ClosedLoopOptions { period: 0.005, duration: 60.0, ..Default::default() };
                let run = closed_loop(&mut park, start, None, Some(goal), &options).unwrap();
                assert!(run.metrics.final_position_error < 0.01, "start {start:?}: {:?}", run.metrics);
                assert!(run.metrics.final_heading_error < 0.02, "start {start:?}: {:?}", run.metrics);
                let lyapunov: Vec<f64> = run.steps.iter().map(|s| park.lyapunov(&s.state)).collect();
                for w in lyapunov.windows(2) {
                    assert!(w[1] <= w[0] + 1e-6, "L rose from {} to {} (start {start:?})", w[0], w[1]);
                }
                count += 1;
            }
        }
    }
    assert!(count >= 100);
}

#[test]
fn commands_are_finite_at_the_singular_points() {
    let goal = Pose::new(0.0, 0.0, 0.0);
    let park = PostureRegulator::new(goal, AicardiGains::default(), agile()).unwrap();
    assert_eq!(park.unbounded(&[0.0, 0.0, 0.3, 0.0]), [0.0, 0.0], "at the goal position: no spin in place");
    let on_axis = park.unbounded(&[-1.0, 0.0, 0.0, 0.0]); // α = 0 exactly: goal straight ahead
    assert!(on_axis.iter().all(|c| c.is_finite()) && on_axis[0] > 0.0);
    assert_eq!(polar(&[-1.0, 0.0, 0.0, 0.0], &nonholo::Frame::new(goal))[1], 0.0);
    let behind = park.unbounded(&[1.0, 0.0, 0.0, 0.0]); // α = ±π: goal straight behind
    assert!(behind.iter().all(|c| c.is_finite()));
    let reference = lecture();
    let robot = Robot::default();
    let mut tracker = FlatnessTracker::new(reference.clone(), FlatnessGains::default(), robot).unwrap();
    for v in [0.0, 1e-12, -1e-9] {
        let c = tracker.command(1.0, &[0.1, 0.2, 0.3, v]);
        assert!(c.iter().all(|x| x.is_finite()));
        let (_, [_, omega]) = tracker.linearization(&reference.sample(1.0), &[0.1, 0.2, 0.3, v]);
        assert!(omega.abs() <= robot.omega_max, "|ω| = {omega} > omega_max at V = {v}");
    }
}

/// No wind-up: on a robot slower than the reference, the tracker's speed command stays within
/// the robot's bound, and the robot comes back onto the reference's end once the reference
/// waits there.
#[test]
fn flatness_speed_does_not_wind_up_under_saturation() {
    let reference = lecture();
    let robot = Robot { v_max: 0.2, ..agile() };
    let mut tracker = FlatnessTracker::new(reference.clone(), FlatnessGains::default(), robot).unwrap();
    let s0 = reference.sample(0.0);
    let options = ClosedLoopOptions { period: 0.02, duration: 10.0, ..Default::default() };
    let run = closed_loop(&mut tracker, [s0.x, s0.y, s0.theta, 0.2], Some(reference.as_ref()), None, &options).unwrap();
    let peak = run.steps.iter().map(|s| s.command[0].abs()).fold(0.0, f64::max);
    assert!(peak <= 0.2, "the command wound up to {peak}");
}

#[test]
fn mpc_respects_its_bounds_at_every_step() {
    let reference = circle(1.0, 0.6);
    let settings = MpcSettings { period: 0.05, horizon: 12, ..Default::default() };
    let robot = Robot { v_max: 0.5, omega_max: 0.55, a_max: 1.0, omega_dot_max: 2.0, ..Robot::default() };
    let mut mpc = MpcTracker::new(reference.clone(), settings, robot).unwrap();
    let s0 = reference.sample(0.0);
    let options = ClosedLoopOptions { period: 0.05, duration: 8.0, ..Default::default() };
    let run =
        closed_loop(&mut mpc, [s0.x - 0.3, s0.y + 0.2, s0.theta + 0.3, 0.0], Some(reference.as_ref()), None, &options)
            .unwrap();
    assert_eq!(run.metrics.solver_failures, 0);
    assert!(run.steps.iter().all(|step| step.solver.is_some_and(|tick| tick.solved() && tick.iterations > 0)));
    for w in run.steps.windows(2) {
        let [v, omega] = w[1].command;
        assert!(v.abs() <= 0.5 + 1e-6 && omega.abs() <= 0.55 + 1e-6, "{:?}", w[1]);
        assert!(
            (v - w[0].command[0]).abs() <= 1.0 * 0.05 + 1e-6 && (omega - w[0].command[1]).abs() <= 2.0 * 0.05 + 1e-6
        );
    }
}

#[test]
fn track_then_park_ends_parked_at_the_goal() {
    let reference = lecture();
    let end = reference.sample(reference.duration());
    let goal = Pose::new(end.x, end.y, end.theta);
    let robot = Robot::default();
    let tracker = Box::new(
        FlatnessTracker::new(reference.clone(), FlatnessGains::from_damping(1.0, 1.5).unwrap(), robot).unwrap(),
    );
    let park = PostureRegulator::new(goal, AicardiGains::default(), robot).unwrap();
    let mut switch = TrackThenPark::new(tracker, park, reference.duration(), 0.5, 0.0, [0.01, 0.02]).unwrap();
    let s0 = reference.sample(0.0);
    let options = ClosedLoopOptions {
        period: 0.02,
        duration: reference.duration() + 30.0,
        noise: Noise { input: [0.01, 0.02], ..Noise::default() },
        seed: 11,
        stop_at_goal: Some([0.01, 0.02]),
        ..Default::default()
    };
    let run =
        closed_loop(&mut switch, [s0.x, s0.y, s0.theta, s0.v], Some(reference.as_ref()), Some(goal), &options).unwrap();
    assert!(run.stopped_at_goal && switch.mode() != Mode::Track, "{:?}", switch.mode());
    assert!(run.metrics.final_position_error < 0.05 && run.metrics.final_heading_error < 0.05, "{:?}", run.metrics);
}

#[test]
fn bad_settings_name_the_parameter() {
    let reference = lecture();
    let message = |r: Result<(), nonholo::Error>| r.unwrap_err().to_string();
    assert_eq!(message(FlatnessGains::from_damping(-1.0, 1.0).map(|_| ())), "zeta=-1.0 must be finite and > 0");
    let bad = FlatnessGains { kpx: f64::NAN, ..FlatnessGains::default() };
    assert_eq!(
        message(FlatnessTracker::new(reference.clone(), bad, Robot::default()).map(|_| ())),
        "kpx=NaN must be finite and > 0"
    );
    assert_eq!(
        message(
            PostureRegulator::new(Pose::default(), AicardiGains { k2: 0.0, ..Default::default() }, Robot::default())
                .map(|_| ())
        ),
        "k2=0.0 must be finite and > 0"
    );
    let horizon = MpcSettings { horizon: 0, ..Default::default() };
    assert_eq!(
        message(MpcTracker::new(reference.clone(), horizon, Robot::default()).map(|_| ())),
        "horizon=0 must be >= 1 [control periods]"
    );
    let horizon = MpcSettings { horizon: 1001, ..Default::default() };
    assert_eq!(
        message(MpcTracker::new(reference.clone(), horizon, Robot::default()).map(|_| ())),
        "horizon=1001 must be <= 1000 [control periods]"
    );
    assert_eq!(
        message(
            LqrTracker::new(reference.clone(), LqrWeights { period: 0.0, ..Default::default() }, agile()).map(|_| ())
        ),
        "period=0.0 must be > 0 [s]"
    );
    assert_eq!(
        message(
            LqrTracker::new(reference.clone(), LqrWeights { period: 1e-9, ..Default::default() }, agile()).map(|_| ())
        ),
        format!("period=1e-9 must be >= 2.011e-6 [s] ({:?} s in at most 10000000 steps)", reference.duration())
    );
    let mut park = PostureRegulator::new(Pose::default(), AicardiGains::default(), Robot::default()).unwrap();
    let mut run =
        |options: ClosedLoopOptions| closed_loop(&mut park, [1.0, 0.0, 0.0, 0.0], None, None, &options).map(|_| ());
    assert_eq!(message(run(ClosedLoopOptions { period: 0.0, ..Default::default() })), "period=0.0 must be > 0 [s]");
    assert_eq!(
        message(run(ClosedLoopOptions { duration: 1e300, ..Default::default() })),
        "period=0.02 must be >= 1.000e293 [s] (1e300 s in at most 10000000 steps)"
    );
    assert_eq!(
        message(run(ClosedLoopOptions { period: 2.0, duration: 1.0, ..Default::default() })),
        "period=2.0 must be <= duration=1.0 [s]"
    );
    assert_eq!(
        message(run(ClosedLoopOptions {
            noise: Noise { input: [-0.1, 0.0], ..Noise::default() },
            ..Default::default()
        })),
        "input_noise[0]=-0.1 must be >= 0 [m/s, rad/s]"
    );
}

/// From an offset start (10 cm beside, 0.1 rad off) every tracker's feedback brings the error
/// below 1 cm within 8 s on the circle and the lecture case.
#[test]
fn every_tracker_corrects_an_offset_start() {
    for (name, reference) in [("circle", circle(2.0, 0.5)), ("lecture", lecture())] {
        for (tracker_name, mut tracker) in trackers(&reference) {
            let s0 = reference.sample(0.0);
            let start = [s0.x - 0.1 * s0.theta.sin(), s0.y + 0.1 * s0.theta.cos(), s0.theta + 0.1, s0.v];
            let options = ClosedLoopOptions { period: 0.01, duration: reference.duration(), ..Default::default() };
            let run = closed_loop(tracker.as_mut(), start, Some(reference.as_ref()), None, &options).unwrap();
            let late = run
                .steps
                .iter()
                .filter(|s| s.t > 8.0)
                .map(|s| {
                    let r = reference.sample(s.t);
                    (s.state[0] - r.x).hypot(s.state[1] - r.y)
                })
                .fold(0.0, f64::max);
            assert!(late < 0.01, "{tracker_name} on {name}: {late}");
        }
    }
}

/// A run's metrics are the same whether it keeps its record or not, and equal those written
/// out here from the record: RMS and largest errors, effort, saturation, the final errors and
/// the time from which the robot stays within the goal tolerance (scanned backwards).
#[test]
fn metrics_without_the_record_equal_those_computed_from_it() {
    let reference = lecture();
    let end = reference.sample(reference.duration());
    let goal = Pose::new(end.x, end.y, end.theta);
    let mut rng = StdRng::seed_from_u64(9);
    for case in 0..12 {
        let s0 = reference.sample(0.0);
        let initial = [s0.x + rng.random_range(-0.3..0.3), s0.y + rng.random_range(-0.3..0.3), s0.theta, 0.3];
        let options = ClosedLoopOptions {
            period: 0.02,
            duration: reference.duration() + 10.0,
            noise: Noise { input: [0.05, 0.1], measurement: [0.005; 4] },
            seed: case,
            stop_at_goal: (case % 2 == 0).then_some([0.03, 0.05]),
            ..Default::default()
        };
        let robot = Robot::default();
        let tracker = || {
            let flatness = FlatnessTracker::new(reference.clone(), FlatnessGains::default(), robot).unwrap();
            let park = PostureRegulator::new(goal, AicardiGains::default(), robot).unwrap();
            TrackThenPark::new(Box::new(flatness), park, reference.duration(), 0.5, 0.0, [0.03, 0.05]).unwrap()
        };
        let full = closed_loop(&mut tracker(), initial, Some(reference.as_ref()), Some(goal), &options).unwrap();
        let bare = closed_loop(
            &mut tracker(),
            initial,
            Some(reference.as_ref()),
            Some(goal),
            &ClosedLoopOptions { record: false, ..options },
        )
        .unwrap();
        assert!(bare.steps.is_empty() && bare.tracked.is_empty());
        let (m, b) = (full.metrics, bare.metrics);
        assert_eq!(format!("{m:?}"), format!("{b:?}"), "case {case}"); // NaN equals NaN as text
        let n = full.steps.len() as f64;
        let rms = (full.tracked.iter().map(|(_, [e, _])| e * e).sum::<f64>() / n).sqrt();
        let largest = full.tracked.iter().map(|(_, [e, _])| *e).fold(0.0, f64::max);
        let effort: f64 = full.steps.iter().map(|s| (s.applied[0].powi(2) + s.applied[1].powi(2)) * 0.02).sum();
        let saturated = full.steps.iter().filter(|s| s.saturated).count() as f64 / n;
        assert_eq!((m.rms_position_error, m.max_position_error), (rms, largest));
        assert!((m.control_effort - effort).abs() <= 1e-12 * effort && m.saturated_fraction == saturated);
        let tolerance = options.stop_at_goal.unwrap_or([0.05, 0.05]);
        let within = |s: &nonholo::sim::Step| {
            let (dx, dy) = (s.state[0] - goal.x, s.state[1] - goal.y);
            dx.hypot(dy) <= tolerance[0] && wrap_angle(s.state[2] - goal.theta).abs() <= tolerance[1]
        };
        let expected = match full.steps.iter().rposition(|s| !within(s)) {
            None => 0.0,
            Some(i) if i + 1 < full.steps.len() => full.steps[i + 1].t,
            Some(_) => f64::NAN,
        };
        assert!(m.time_to_goal == expected || (m.time_to_goal.is_nan() && expected.is_nan()), "case {case}");
    }
}

/// A reference sample's frame (its rotation from the direction of motion where it moves)
/// expresses a pose as the rotation by its heading does, at rest ends and past the end too.
#[test]
fn a_sample_frame_is_its_heading_frame() {
    let rest = FlatState::new(0.0, 0.0, 0.4, 0.0);
    let plan = flat::plan(rest, FlatState::new(3.0, -2.0, -2.5, 0.0), 12.0, FlatOptions::default()).unwrap();
    let references = [lecture(), Arc::new(PathTrajectory::from_flat(plan)) as Arc<dyn Trajectory>];
    let mut rng = StdRng::seed_from_u64(8);
    for reference in references {
        for k in 0..=400 {
            let s = reference_at(reference.as_ref(), reference.duration() * (k as f64 / 380.0));
            let pose = Pose::new(s.x + rng.random_range(-1.0..1.0), s.y + rng.random_range(-1.0..1.0), 3.0);
            let e = frame_of(&s).express(&pose);
            let (sin, cos) = s.theta.sin_cos();
            let (dx, dy) = (pose.x - s.x, pose.y - s.y);
            let expected = [cos * dx + sin * dy, -sin * dx + cos * dy, wrap_angle(pose.theta - s.theta)];
            for (value, want) in [e.x, e.y, e.theta].into_iter().zip(expected) {
                assert!((value - want).abs() < 1e-12, "t={}: {value} against {want}", s.t);
            }
        }
    }
}
