//! Simulation of the models along a reference.

use crate::error::{positive, Result};
use crate::model::{extended_rate, rk4_step, unicycle_rate, ExtendedState, UnicycleState};
use crate::trajectory::{Sample, Trajectory};

/// RK4 from `initial` with the reference's sample at each stage time; step ≤ `dt`, the last
/// step ends at the final time.
fn integrate<const N: usize>(
    reference: &dyn Trajectory,
    dt: f64,
    initial: [f64; N],
    rate: impl Fn(&Sample, &[f64; N]) -> [f64; N],
) -> Result<(Vec<f64>, Vec<[f64; N]>)> {
    positive("dt", dt, "s")?;
    let duration = reference.duration();
    let steps = (duration / dt - 1e-9).ceil().max(1.0) as usize;
    let h = duration / steps as f64;
    let (mut times, mut states) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    let mut state = initial;
    times.push(0.0);
    states.push(state);
    for k in 0..steps {
        state = rk4_step(|t, x| rate(&reference.sample(t), x), k as f64 * h, &state, h);
        times.push((k + 1) as f64 * h);
        states.push(state);
    }
    Ok((times, states))
}

/// Open-loop run of the unicycle: the reference's (V(t), ω(t)) integrated by RK4 from its
/// start pose. Returns the times and states `[x, y, θ]`.
pub fn open_loop_unicycle(reference: &dyn Trajectory, dt: f64) -> Result<(Vec<f64>, Vec<UnicycleState>)> {
    let s = reference.sample(0.0);
    integrate(reference, dt, [s.x, s.y, s.theta], |s, x| unicycle_rate(x, [s.v, s.omega]))
}

/// Open-loop run of the extended unicycle: the reference's (a(t), ω(t)) integrated by RK4
/// from its start state; V is integrated too. Returns the times and states `[x, y, θ, V]`.
pub fn open_loop_extended(reference: &dyn Trajectory, dt: f64) -> Result<(Vec<f64>, Vec<ExtendedState>)> {
    let s = reference.sample(0.0);
    integrate(reference, dt, [s.x, s.y, s.theta, s.v], |s, x| extended_rate(x, [s.a, s.omega]))
}
