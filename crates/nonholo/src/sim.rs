//! Simulation of the models along a reference.

use crate::error::{positive, Result};
use crate::model::{extended_rate, rk4_step, ExtendedState};
use crate::trajectory::Trajectory;

/// Open-loop run: the reference's inputs (a(t), ω(t)) integrated through the extended
/// unicycle from the reference's start state by RK4 with step ≤ `dt` [s] (the last step ends
/// at the final time). Returns the times and states `[x, y, θ, V]`.
pub fn open_loop(reference: &dyn Trajectory, dt: f64) -> Result<(Vec<f64>, Vec<ExtendedState>)> {
    positive("dt", dt, "s")?;
    let duration = reference.duration();
    let steps = (duration / dt - 1e-9).ceil().max(1.0) as usize;
    let h = duration / steps as f64;
    let s0 = reference.sample(0.0);
    let mut state = [s0.x, s0.y, s0.theta, s0.v];
    let (mut times, mut states) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    times.push(0.0);
    states.push(state);
    let inputs = |t: f64, x: &ExtendedState| {
        let s = reference.sample(t);
        extended_rate(x, [s.a, s.omega])
    };
    for k in 0..steps {
        state = rk4_step(inputs, k as f64 * h, &state, h);
        times.push((k + 1) as f64 * h);
        states.push(state);
    }
    Ok((times, states))
}
