//! A batch of Kanayama runs natively (`closed_loop_many`, metrics only): ns per robot-step at
//! 10⁵ robots over 1000 periods of 20 ms, the setting of `benches/batch.py` (its robot, gains,
//! input noise, starts spread by 0.1 m and 0.1 rad, the reference's end as the goal), on the
//! threads of rayon's pool (`RAYON_NUM_THREADS`); median of 5 runs.
//!
//!     cargo bench -p nonholo --bench batch
//!     RAYON_NUM_THREADS=1 cargo bench -p nonholo --bench batch

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;
use std::time::Instant;

use nonholo::control::{KanayamaGains, KanayamaTracker};
use nonholo::flat::{self, FlatOptions, FlatState};
use nonholo::sim::{closed_loop_many, ClosedLoopOptions, Noise, Run};
use nonholo::{PathTrajectory, Pose, Robot, Trajectory};

fn main() {
    let (robots, periods, period) = (100_000, 1000, 0.02);
    let plan = flat::plan(
        FlatState::new(0.0, 0.0, -FRAC_PI_2, 0.5),
        FlatState::new(5.0, 5.0, -FRAC_PI_2, 0.5),
        20.0,
        FlatOptions::default(),
    )
    .expect("the bench's plan");
    let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::from_flat(plan));
    let robot =
        Robot { v_max: 1.0, omega_max: 2.0, a_max: f64::INFINITY, omega_dot_max: f64::INFINITY, ..Robot::default() };
    let gains = KanayamaGains { kx: 1.0, ky: 4.0, ktheta: 2.0 };
    let mut controllers: Vec<KanayamaTracker> = (0..robots)
        .map(|_| KanayamaTracker::new(reference.clone(), gains, robot).expect("the bench's tracker"))
        .collect();
    let (s0, end) = (reference.sample(0.0), reference.sample(reference.duration()));
    // Starts spread evenly over ±0.1 m and ±0.1 rad (a fixed pattern: no generator needed).
    let spread = |i: usize, prime: usize| 0.1 * (((i * prime) % 200) as f64 / 100.0 - 1.0);
    let initial = |i: usize| [s0.x + spread(i, 7919), s0.y + spread(i, 104_729), s0.theta + spread(i, 13), s0.v];
    let mut runs: Vec<Run<'_>> = controllers
        .iter_mut()
        .enumerate()
        .map(|(i, controller)| Run { controller, initial: initial(i), seed: i as u64 })
        .collect();
    let options = ClosedLoopOptions {
        period,
        duration: (periods - 1) as f64 * period,
        noise: Noise { input: [0.02, 0.05], measurement: [0.0; 4] },
        record: false,
        ..Default::default()
    };
    let goal = Some(Pose::new(end.x, end.y, end.theta));
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let start = Instant::now();
            let outcomes =
                closed_loop_many(&mut runs, Some(reference.as_ref()), goal, &options).expect("valid options");
            let elapsed = start.elapsed().as_secs_f64();
            assert!(outcomes.iter().all(|run| run.is_ok()), "every run of the bench completes");
            elapsed
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let threads = rayon::current_num_threads();
    println!(
        "{robots} robots, {periods} periods, {threads} thread(s): {:.1} ns a robot-step (median of 5)",
        times[2] * 1e9 / (robots * periods) as f64
    );
}
