//! Simulation: open-loop runs of the models along a reference, and closed-loop runs of a
//! controller with zero-order hold, seeded noise, saturation and delay.

use std::collections::VecDeque;

use rand::{rngs::StdRng, Rng, SeedableRng};
use rand_distr::StandardNormal;

use crate::control::{reference_at, Controller};
use crate::error::{positive, Result};
use crate::geometry::{wrap_angle, Pose};
use crate::model::{extended_rate, rk4_step, unicycle_rate, unicycle_step_exact, ExtendedState, UnicycleState};
use crate::trajectory::{Sample, Trajectory};

/// RK4 from `initial` with the reference's sample at each stage time; step ≤ `dt`, the last
/// step ends at the final time.
fn integrate<const N: usize>(
    reference: &dyn Trajectory,
    dt: f64,
    initial: [f64; N],
    rate: impl Fn(&Sample, &[f64; N]) -> [f64; N],
) -> Result<(Vec<f64>, Vec<[f64; N]>)> {
    let duration = reference.duration();
    let steps = crate::error::steps("dt", dt, duration)?;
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

/// Options of a closed-loop run. Noise standard deviations are 0 for none; bounds may be
/// infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopOptions {
    /// Control period \[s\]: the command is held (zero-order hold) for one period, during which
    /// the unicycle is integrated exactly; the last period ends at `duration`.
    pub period: f64,
    /// Length of the run \[s\].
    pub duration: f64,
    /// Standard deviation of the noise added to the applied (V [m/s], ω [rad/s]).
    pub input_noise: [f64; 2],
    /// Standard deviation of the noise on the measured (x, y \[m\], θ \[rad\], V [m/s]).
    pub measurement_noise: [f64; 4],
    /// |V| ≤ v_max [m/s] of the actuators.
    pub v_max: f64,
    /// |ω| ≤ omega_max [rad/s] of the actuators.
    pub omega_max: f64,
    /// |ΔV| ≤ a_max·period [m/s²] between two periods.
    pub a_max: f64,
    /// Actuation delay [control periods]: the command applied is the one issued this many
    /// periods before (zero before the first).
    pub delay: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Stop once within (position \[m\], heading \[rad\]) of the goal at a speed below
    /// 0.01 m/s and 0.01 rad/s, if set.
    pub stop_at_goal: Option<[f64; 2]>,
}

impl Default for ClosedLoopOptions {
    fn default() -> Self {
        ClosedLoopOptions {
            period: 0.02,
            duration: 30.0,
            input_noise: [0.0; 2],
            measurement_noise: [0.0; 4],
            v_max: f64::INFINITY,
            omega_max: f64::INFINITY,
            a_max: f64::INFINITY,
            delay: 0,
            seed: 0,
            stop_at_goal: None,
        }
    }
}

/// One period of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Time at the start of the period \[s\].
    pub t: f64,
    /// True state `[x, y, θ, V]` (V: the speed applied in the previous period).
    pub state: ExtendedState,
    /// What the controller measured.
    pub measured: ExtendedState,
    /// The controller's command `[V, ω]`.
    pub command: [f64; 2],
    /// The command applied after delay, rate limit, noise and saturation.
    pub applied: [f64; 2],
    /// Whether a bound clipped the applied command.
    pub saturated: bool,
}

/// Metrics of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// RMS of the distance to the reference \[m\] (to its final pose after its end).
    pub rms_position_error: f64,
    /// Largest distance to the reference \[m\].
    pub max_position_error: f64,
    /// RMS of the wrapped heading error \[rad\].
    pub rms_heading_error: f64,
    /// Largest |heading error| \[rad\].
    pub max_heading_error: f64,
    /// Distance from the final position to the goal \[m\].
    pub final_position_error: f64,
    /// |wrapped final heading − goal heading| \[rad\].
    pub final_heading_error: f64,
    /// First time from which the robot stays within the goal tolerance \[s\]; NaN if never.
    pub time_to_goal: f64,
    /// ∫ (V² + ω²) dt of the applied command [m²/s, rad²/s].
    pub control_effort: f64,
    /// Fraction of periods in which a bound clipped the command.
    pub saturated_fraction: f64,
}

/// The record of a closed-loop run, with its metrics.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// One record per period; the last holds the final state (and repeats its command).
    pub steps: Vec<Step>,
    /// Metrics against the reference and the goal.
    pub metrics: Metrics,
    /// Whether the run stopped early at the goal.
    pub stopped_at_goal: bool,
}

/// Standard deviations of input noise (V, ω) and measurement noise (x, y, θ, V) must be ≥ 0.
pub(crate) fn check_noise(input: &[f64; 2], measurement: &[f64; 4]) -> Result<()> {
    for (i, &s) in input.iter().enumerate() {
        crate::error::non_negative(&format!("input_noise[{i}]"), s, "m/s, rad/s")?;
    }
    for (i, &s) in measurement.iter().enumerate() {
        crate::error::non_negative(&format!("measurement_noise[{i}]"), s, "m, m, rad, m/s")?;
    }
    Ok(())
}

/// Checks `options`; returns the number of control periods.
fn validate(options: &ClosedLoopOptions) -> Result<usize> {
    positive("duration", options.duration, "s")?;
    let steps = crate::error::steps("period", options.period, options.duration)?;
    if options.period > options.duration {
        return Err(crate::Error::invalid("period", options.period, format!("<= duration={:?} [s]", options.duration)));
    }
    crate::error::count_in("delay", options.delay, 0..=steps, "[control periods] (the run's)")?;
    check_noise(&options.input_noise, &options.measurement_noise)?;
    crate::error::positive_or_inf("v_max", options.v_max, "m/s")?;
    crate::error::positive_or_inf("omega_max", options.omega_max, "rad/s")?;
    crate::error::positive_or_inf("a_max", options.a_max, "m/s^2")?;
    if let Some([p, h]) = options.stop_at_goal {
        positive("stop_at_goal[0]", p, "m")?;
        positive("stop_at_goal[1]", h, "rad")?;
    }
    Ok(steps)
}

/// Runs `controller` in closed loop on the unicycle from `initial` `[x, y, θ, V]`; errors are
/// measured against `reference` (if any) and the final pose against `goal` (if any).
pub fn closed_loop(
    controller: &mut dyn Controller,
    initial: ExtendedState,
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Result<ClosedLoop> {
    let steps = validate(options)?;
    crate::error::finite_each("initial", &initial)?;
    let mut rng = StdRng::seed_from_u64(options.seed);
    let normal =
        |rng: &mut StdRng, sigma: f64| if sigma > 0.0 { sigma * rng.sample::<f64, _>(StandardNormal) } else { 0.0 };
    let mut queue: VecDeque<[f64; 2]> = std::iter::repeat_n([0.0; 2], options.delay).collect();
    let mut record = Vec::with_capacity(steps + 1);
    let mut state = initial;
    let mut previous_v = initial[3];
    let mut stopped = false;
    controller.reset();
    for k in 0..=steps {
        let t = (k as f64 * options.period).min(options.duration);
        let mut measured = state;
        for (i, m) in measured.iter_mut().enumerate() {
            *m += normal(&mut rng, options.measurement_noise[i]);
        }
        let command = controller.command(t, &measured);
        queue.push_back(command);
        let issued = queue.pop_front().unwrap_or(command);
        let dv = options.a_max * options.period;
        let limited = issued[0].clamp(previous_v - dv, previous_v + dv);
        let noisy =
            [limited + normal(&mut rng, options.input_noise[0]), issued[1] + normal(&mut rng, options.input_noise[1])];
        let clipped =
            [noisy[0].clamp(-options.v_max, options.v_max), noisy[1].clamp(-options.omega_max, options.omega_max)];
        let saturated = clipped != noisy || limited != issued[0];
        let finite = command.iter().all(|c| c.is_finite());
        if !finite {
            return Err(crate::Error::Infeasible(format!(
                "the controller returned a non-finite command {command:?} at t={t:?} s"
            )));
        }
        record.push(Step { t, state, measured, command, applied: clipped, saturated });
        if let (Some(goal), Some([tol_p, tol_h])) = (goal, options.stop_at_goal) {
            let at_goal = (state[0] - goal.x).hypot(state[1] - goal.y) <= tol_p
                && wrap_angle(state[2] - goal.theta).abs() <= tol_h
                && clipped[0].abs() < 0.01
                && clipped[1].abs() < 0.01;
            if at_goal {
                stopped = true;
                break;
            }
        }
        if k == steps {
            break;
        }
        // The last period is shortened so that the run ends at `duration`.
        let h = options.period.min(options.duration - t);
        let pose = unicycle_step_exact(&[state[0], state[1], state[2]], clipped, h);
        state = [pose[0], pose[1], pose[2], clipped[0]];
        previous_v = clipped[0];
    }
    let metrics = metrics(&record, reference, goal, options);
    Ok(ClosedLoop { steps: record, metrics, stopped_at_goal: stopped })
}

/// The distance \[m\] and the |wrapped heading difference| \[rad\] from a state to a reference
/// sample.
pub fn tracking_errors(state: &ExtendedState, reference: &Sample) -> [f64; 2] {
    [(state[0] - reference.x).hypot(state[1] - reference.y), wrap_angle(state[2] - reference.theta).abs()]
}

fn metrics(
    steps: &[Step],
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Metrics {
    let mut m = Metrics { time_to_goal: f64::NAN, ..Metrics::default() };
    let n = steps.len() as f64;
    if let Some(reference) = reference {
        let (mut sum_p, mut sum_h) = (0.0, 0.0);
        for s in steps {
            let [e, h] = tracking_errors(&s.state, &reference_at(reference, s.t));
            sum_p += e * e;
            sum_h += h * h;
            m.max_position_error = m.max_position_error.max(e);
            m.max_heading_error = m.max_heading_error.max(h);
        }
        m.rms_position_error = (sum_p / n).sqrt();
        m.rms_heading_error = (sum_h / n).sqrt();
    }
    if let (Some(goal), Some(last)) = (goal, steps.last()) {
        m.final_position_error = (last.state[0] - goal.x).hypot(last.state[1] - goal.y);
        m.final_heading_error = wrap_angle(last.state[2] - goal.theta).abs();
        let [tol_p, tol_h] = options.stop_at_goal.unwrap_or([0.05, 0.05]);
        let within = |s: &Step| {
            (s.state[0] - goal.x).hypot(s.state[1] - goal.y) <= tol_p
                && wrap_angle(s.state[2] - goal.theta).abs() <= tol_h
        };
        let outside_after = steps.iter().rposition(|s| !within(s));
        m.time_to_goal = match outside_after {
            None => 0.0,
            Some(i) if i + 1 < steps.len() => steps[i + 1].t,
            Some(_) => f64::NAN,
        };
    }
    m.control_effort = steps.iter().map(|s| (s.applied[0].powi(2) + s.applied[1].powi(2)) * options.period).sum();
    m.saturated_fraction = steps.iter().filter(|s| s.saturated).count() as f64 / n;
    m
}
