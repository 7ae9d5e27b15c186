use nonholo::control::{
    mpc::{MpcSettings, MpcTracker},
    Controller,
};
use nonholo::flat::{self, FlatOptions};
use nonholo::{PathTrajectory, Robot, Trajectory};
use std::sync::Arc;
use std::time::Instant;
fn main() {
    let plan = flat::plan(flat::LECTURE_START, flat::LECTURE_GOAL, flat::LECTURE_TF, FlatOptions::default()).unwrap();
    let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::from_flat(plan));
    for rates in [false, true] {
        for horizon in [5, 10, 20, 40] {
            let robot = if rates {
                Robot { v_max: 1.0, omega_max: 2.0, a_max: 1.0, omega_dot_max: 4.0, ..Robot::default() }
            } else {
                Robot {
                    v_max: 1.0,
                    omega_max: 2.0,
                    a_max: f64::INFINITY,
                    omega_dot_max: f64::INFINITY,
                    ..Robot::default()
                }
            };
            let mut mpc =
                MpcTracker::new(reference.clone(), MpcSettings { horizon, period: 0.02, ..Default::default() }, robot)
                    .unwrap();
            let mut times = vec![];
            for k in 0..300 {
                let t = 0.02 * k as f64;
                let s = reference.sample(t);
                let start = Instant::now();
                let c = mpc.command(t, &[s.x + 0.05, s.y - 0.03, s.theta + 0.05, s.v]);
                times.push(start.elapsed().as_secs_f64());
                assert!(c[0].is_finite());
            }
            times.sort_by(f64::total_cmp);
            println!(
                "rates {rates} horizon {horizon}: median {:.1} us, failures {} iters {}",
                times[150] * 1e6,
                mpc.failures(),
                mpc.iterations()
            );
        }
    }
}
