//! Per-tick cost of each controller, called natively: median over 21 repeats of the time of
//! 20 000 calls (200 for MPC) at varying times and states, tracking the lecture's flat plan
//! (and on its path under the time-optimal law, Kanayama's under each timing law); then the
//! MPC's tick over its horizon, median and slowest of 200 ticks at 50 Hz along the plan, 5 cm
//! off (the ticks of `benches/controllers.py`'s MPC table). Prints markdown tables.
//!
//!     cargo bench -p nonholo --bench controllers

use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use nonholo::control::*;
use nonholo::flat::{self, FlatOptions};
use nonholo::timing::{LectureRescaling, TimingLaw, UniformLaw};
use nonholo::{PathTrajectory, Pose, Robot, Trajectory};

fn per_call(controller: &mut dyn Controller, duration: f64, calls: usize) -> f64 {
    // The times and states made before the clock starts: the loop times the calls alone.
    let inputs: Vec<(f64, [f64; 4])> = (0..calls)
        .map(|k| {
            let t = duration * k as f64 / calls as f64;
            (t, [0.01 * (k % 7) as f64, 0.02 * (k % 5) as f64, 0.1 * (k % 3) as f64, 0.4])
        })
        .collect();
    let mut times = Vec::new();
    for _ in 0..21 {
        let start = Instant::now();
        for (t, state) in &inputs {
            black_box(controller.command(black_box(*t), black_box(state)));
        }
        times.push(start.elapsed().as_secs_f64() / calls as f64);
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The four trackers of `reference` with their default gains, for `robot`.
fn trackers(reference: &Arc<dyn Trajectory>, robot: Robot) -> Vec<(&'static str, Box<dyn Controller>)> {
    let r = || reference.clone();
    vec![
        ("flatness", Box::new(FlatnessTracker::new(r(), FlatnessGains::default(), robot).unwrap())),
        ("pure_pursuit", Box::new(PurePursuit::new(r(), PursuitSettings::default(), robot).unwrap())),
        (
            "regulated_pure_pursuit",
            Box::new(RegulatedPurePursuit::new(r(), RegulatedPursuitSettings::default(), robot).unwrap()),
        ),
        ("lqr", Box::new(LqrTracker::new(r(), LqrWeights::default(), robot).unwrap())),
        ("kanayama", Box::new(KanayamaTracker::new(r(), KanayamaGains::default(), robot).unwrap())),
    ]
}

fn main() {
    let plan = PathTrajectory::from_flat(
        flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap(),
    );
    let reference: Arc<dyn Trajectory> = Arc::new(plan.clone());
    let duration = reference.duration();
    let goal = Pose::new(5.0, 5.0, -PI / 2.0);
    // The robot of the Python suite (nonholo.suite.ROBOT).
    let robot = Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, ..Robot::default() };
    let free_rates = Robot { a_max: f64::INFINITY, omega_dot_max: f64::INFINITY, ..robot };
    let r = || reference.clone();
    let mut controllers = trackers(&reference, robot);
    controllers.extend::<[(&str, Box<dyn Controller>); 3]>([
        ("mpc", Box::new(MpcTracker::new(r(), MpcSettings::default(), robot).unwrap())),
        ("mpc, no rate bounds", Box::new(MpcTracker::new(r(), MpcSettings::default(), free_rates).unwrap())),
        ("posture (Aicardi)", Box::new(PostureRegulator::new(goal, AicardiGains::default(), robot).unwrap())),
    ]);
    println!("| controller | native ns/call |");
    println!("|---|---:|");
    for (name, controller) in controllers.iter_mut() {
        let calls = if name.starts_with("mpc") { 200 } else { 20_000 };
        println!("| {name} | {:.0} |", 1e9 * per_call(controller.as_mut(), duration, calls));
    }
    // The same path under its certified time-optimal law (the suite's references are timed so):
    // a sample finds its interval among the law's knots.
    let path = plan.path().clone();
    let law =
        nonholo::timing::time_optimal(path.as_ref(), &robot.scaled(0.5), 0.5, 0.5, Default::default()).unwrap().law;
    let knots = law.knots().len();
    let timed: Arc<dyn Trajectory> = Arc::new(PathTrajectory::new(path.clone(), Arc::new(law)));
    println!();
    println!("| tracker, the lecture's path time-optimal ({knots} knots) | native ns/call |");
    println!("|---|---:|");
    for (name, tracker) in trackers(&timed, robot).iter_mut() {
        println!("| {name}, time-optimal | {:.0} |", 1e9 * per_call(tracker.as_mut(), timed.duration(), 20_000));
    }
    // Kanayama's law on the same path under each timing law: the sample finds u(t) its way.
    println!();
    println!("| Kanayama, the lecture's path under | native ns/call |");
    println!("|---|---:|");
    let laws: [(&str, Arc<dyn TimingLaw>); 3] = [
        ("its own time (identity)", plan.law().clone()),
        (
            "the lecture's rescaling to 0.5 m/s, 0.5 rad/s",
            Arc::new(LectureRescaling::new(path.clone(), plan.law().clone(), 0.5, 0.5, None, 1000).unwrap()),
        ),
        ("the uniform law over 20 s", Arc::new(UniformLaw::new(path.clone(), 20.0).unwrap())),
    ];
    for (name, law) in laws {
        let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::new(path.clone(), law));
        let mut tracker = KanayamaTracker::new(reference.clone(), KanayamaGains::default(), robot).unwrap();
        println!("| {name} | {:.0} |", 1e9 * per_call(&mut tracker, reference.duration(), 20_000));
    }
    println!();
    println!("| MPC horizon | rate bounds | median ns/tick | slowest ns/tick |");
    println!("|---:|---|---:|---:|");
    for horizon in [5, 10, 20, 40] {
        for robot in [robot, free_rates] {
            let settings = MpcSettings { horizon, period: 0.02, ..Default::default() };
            let mut mpc = MpcTracker::new(r(), settings, robot).unwrap();
            let mut times: Vec<f64> = (0..200)
                .map(|k| {
                    let t = 4.0 * k as f64 / 199.0;
                    let s = reference.sample(t);
                    let state = [s.x + 0.05, s.y - 0.03, s.theta + 0.05, s.v];
                    let start = Instant::now();
                    black_box(mpc.command(black_box(t), black_box(&state)));
                    start.elapsed().as_secs_f64()
                })
                .collect();
            times.sort_by(f64::total_cmp);
            let rates = if robot.a_max.is_finite() { "yes" } else { "no" };
            println!("| {horizon} | {rates} | {:.0} | {:.0} |", 1e9 * times[100], 1e9 * times[199]);
        }
    }
}
