use nonholo::control::*;
use nonholo::flat::{self, FlatOptions};
use nonholo::sim::{closed_loop_many, ClosedLoopOptions, Noise, Run};
use nonholo::{PathTrajectory, Robot, Trajectory};
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let n: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1000);
    let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::from_flat(
        flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap(),
    ));
    let robot =
        Robot { v_max: 1.0, omega_max: 2.0, a_max: f64::INFINITY, omega_dot_max: f64::INFINITY, ..Robot::default() };
    let mut ctrls: Vec<Box<dyn Controller>> = (0..n)
        .map(|_| {
            Box::new(KanayamaTracker::new(reference.clone(), KanayamaGains::default(), robot).unwrap())
                as Box<dyn Controller>
        })
        .collect();
    let s0 = reference.sample(0.0);
    let options = ClosedLoopOptions {
        period: 0.02,
        duration: 4.0,
        noise: Noise { input: [0.02, 0.05], ..Default::default() },
        record: false,
        ..Default::default()
    };
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut runs: Vec<Run> = ctrls
            .iter_mut()
            .enumerate()
            .map(|(i, c)| Run {
                controller: c.as_mut(),
                initial: [s0.x + 0.001 * (i % 100) as f64, s0.y, s0.theta, 0.3],
                seed: i as u64,
            })
            .collect();
        let start = Instant::now();
        let out = closed_loop_many(&mut runs, Some(reference.as_ref()), None, &options);
        let el = start.elapsed().as_secs_f64();
        assert!(out.iter().all(|r| r.is_ok()));
        best = best.min(el / (n as f64 * 201.0) * 1e9);
    }
    println!("{best:.1} ns per robot-step");
}
