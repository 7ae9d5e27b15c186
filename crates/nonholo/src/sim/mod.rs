//! Simulation: open-loop runs of the models along a reference, and closed-loop runs of a
//! controller through the [`Plant`] (zero-order hold, delay, the robot's limits, seeded noise).

pub mod batch;
pub mod lanes;
pub mod noise;
pub mod plant;

pub use batch::{closed_loop_many, Run};
pub use noise::Noise;
pub use plant::{advance, Actuation, Plant};

use std::sync::Arc;

use crate::control::{pose_of, pose_of_state, reference_at, reference_pose_at, Controller, Mode, SolverTick};
use crate::error::{positive, Result};
use crate::geometry::Pose;
use crate::model::{extended_rate, rk4_step, unicycle_rate, ExtendedState, UnicycleState};
use crate::robot::{Robot, AT_REST};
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

/// Options of a closed-loop run. The robot, with its limits, is the controller's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopOptions {
    /// Control period \[s\]: the command is held (zero-order hold) for one period, during which
    /// the unicycle is integrated exactly; the last period ends at `duration`.
    pub period: f64,
    /// Length of the run \[s\].
    pub duration: f64,
    /// Noise on the motion and on the estimate.
    pub noise: Noise,
    /// Actuation delay [control periods]: the command applied is the one issued this many
    /// periods before (zero before the first).
    pub delay: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Stop once within (position \[m\], heading \[rad\]) of the goal with the limited command
    /// at rest (below [`AT_REST`]), if set.
    pub stop_at_goal: Option<[f64; 2]>,
    /// Keep the record of every period (else only the metrics, which are the same either way).
    pub record: bool,
}

impl Default for ClosedLoopOptions {
    fn default() -> Self {
        ClosedLoopOptions {
            period: 0.02,
            duration: 30.0,
            noise: Noise::default(),
            delay: 0,
            seed: 0,
            stop_at_goal: None,
            record: true,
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
    /// What the actuators made of the command (delay, then the robot's limits).
    pub limited: [f64; 2],
    /// The motion input: the limited command plus the input noise.
    pub applied: [f64; 2],
    /// Whether a limit changed the command that reached the actuators.
    pub saturated: bool,
    /// What the controller's optimization did this period (MPC: its QP's status and
    /// iterations; see [`Step::solver_failed`]); None without one.
    pub solver: Option<SolverTick>,
    /// The controller's mode.
    pub mode: Mode,
}

impl Step {
    /// Whether the controller's optimization failed this period (an MPC tick stopped by its
    /// budget, its command the plan it reached, or infeasible, its command the last plan's).
    pub fn solver_failed(&self) -> bool {
        SolverTick::failed(self.solver)
    }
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
    /// Fraction of periods in which a limit changed the command.
    pub saturated_fraction: f64,
    /// Periods where the controller's optimization was not solved to tolerance.
    pub solver_failures: usize,
}

/// The record of a closed-loop run, with its metrics.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// One record per period; the last holds the final state (and repeats its command).
    pub steps: Vec<Step>,
    /// With a reference, per step: its sample at the step's time (its final pose at rest after
    /// its end) and the errors to it, [distance \[m\], |heading difference| \[rad\]].
    pub tracked: Vec<(Sample, [f64; 2])>,
    /// Metrics against the reference and the goal.
    pub metrics: Metrics,
    /// Whether the run stopped early at the goal.
    pub stopped_at_goal: bool,
}

/// Checks `options`; returns the number of control periods.
fn validate(options: &ClosedLoopOptions) -> Result<usize> {
    positive("duration", options.duration, "s")?;
    let steps = crate::error::steps("period", options.period, options.duration)?;
    if options.period > options.duration {
        return Err(crate::Error::invalid("period", options.period, format!("<= duration={:?} [s]", options.duration)));
    }
    crate::error::count_in("delay", options.delay, 0..=steps, "[control periods] (the run's)")?;
    options.noise.validate()?;
    if let Some([p, h]) = options.stop_at_goal {
        positive("stop_at_goal[0]", p, "m")?;
        positive("stop_at_goal[1]", h, "rad")?;
    }
    Ok(steps)
}

/// Whether `controller` tracks `reference` itself through its sample at t
/// ([`Controller::sampled`]).
fn shares_sample(controller: &dyn Controller, reference: Option<&dyn Trajectory>) -> bool {
    match (controller.sampled(), reference) {
        (Some(own), Some(run)) => std::ptr::addr_eq(Arc::as_ptr(own), run as *const dyn Trajectory),
        _ => false,
    }
}

/// Checks a run's options, initial state and robot, in that order; returns the number of
/// control periods.
fn check_run(robot: &Robot, initial: &ExtendedState, options: &ClosedLoopOptions) -> Result<usize> {
    let steps = validate(options)?;
    crate::error::finite_each("initial", initial)?;
    robot.validate()?;
    Ok(steps)
}

/// Runs `controller` in closed loop on its robot from `initial` `[x, y, θ, V]`, through the
/// [`Plant`]; errors are measured against `reference` (if any) and the final pose against
/// `goal` (if any). Without `options.record` the run keeps no record, only its metrics.
pub fn closed_loop(
    controller: &mut dyn Controller,
    initial: ExtendedState,
    reference: Option<&dyn Trajectory>,
    goal: Option<Pose>,
    options: &ClosedLoopOptions,
) -> Result<ClosedLoop> {
    let mut lanes = [Lane::new(controller, initial, reference, goal, options)];
    side_by_side(&mut lanes, reference, options);
    let [lane] = lanes;
    lane.map(Lane::finish)
}

/// Runs `lanes` (runs with the same `options` but their seeds) to their ends, a period of each
/// at a time, the reference sampled once per period for all that want its sample; a lane that
/// fails becomes its error.
fn side_by_side(lanes: &mut [Result<Lane<'_>>], reference: Option<&dyn Trajectory>, options: &ClosedLoopOptions) {
    let mut running: Vec<bool> = lanes.iter().map(|lane| lane.is_ok()).collect();
    let steps = lanes.iter().flatten().map(|lane| lane.steps).next().unwrap_or(0);
    for k in 0..=steps {
        let wanted = lanes.iter().zip(&running).any(|(lane, &on)| on && lane.as_ref().is_ok_and(Lane::wants_sample));
        let sample = reference.filter(|_| wanted).map(|r| reference_at(r, period_time(k, options)));
        for (lane, on) in lanes.iter_mut().zip(running.iter_mut()).filter(|(_, on)| **on) {
            let Ok(run) = lane else { continue };
            let sample = sample.as_ref().filter(|_| run.wants_sample());
            match run.period(k, reference, sample) {
                Ok(more) => *on = more,
                Err(error) => {
                    *lane = Err(error);
                    *on = false;
                }
            }
        }
        if !running.contains(&true) {
            break;
        }
    }
}

/// The time of period k \[s\].
fn period_time(k: usize, options: &ClosedLoopOptions) -> f64 {
    (k as f64 * options.period).min(options.duration)
}

/// One closed-loop run, period by period: [`closed_loop`] runs one, a batch many side by side
/// ([`side_by_side`]), so that they share the reference's sample.
struct Lane<'c> {
    controller: &'c mut dyn Controller,
    /// Whether the controller tracks the run's reference through its sample at t
    /// ([`Controller::sampled`]): it is then given the run's sample instead of taking its own.
    shares_sample: bool,
    plant: Plant,
    options: ClosedLoopOptions,
    goal: Option<Pose>,
    steps: usize,
    state: ExtendedState,
    record: Vec<Step>,
    tracked: Vec<(Sample, [f64; 2])>,
    tally: Tally<1>,
    stopped: bool,
}

impl<'c> Lane<'c> {
    fn new(
        controller: &'c mut dyn Controller,
        initial: ExtendedState,
        reference: Option<&dyn Trajectory>,
        goal: Option<Pose>,
        options: &ClosedLoopOptions,
    ) -> Result<Self> {
        let steps = check_run(controller.robot(), &initial, options)?;
        controller.check_start(&initial)?;
        let plant =
            Plant::new(*controller.robot(), options.period, options.noise, options.delay, options.seed, initial[3])?;
        let shares_sample = shares_sample(controller, reference);
        let capacity = if options.record { steps + 1 } else { 0 };
        controller.reset();
        Ok(Lane {
            controller,
            shares_sample,
            plant,
            options: *options,
            goal,
            steps,
            state: initial,
            record: Vec::with_capacity(capacity),
            tracked: Vec::with_capacity(capacity),
            tally: Tally::new(goal, options),
            stopped: false,
        })
    }

    /// Whether the period needs the reference's whole sample (else only its pose is computed,
    /// for the errors).
    fn wants_sample(&self) -> bool {
        self.shares_sample || self.options.record
    }

    /// Period k, given the reference's sample at its time where [`Lane::wants_sample`]; false
    /// once the run is over.
    fn period(&mut self, k: usize, reference: Option<&dyn Trajectory>, sample: Option<&Sample>) -> Result<bool> {
        let (t, state) = (period_time(k, &self.options), self.state);
        let measured = self.plant.measure(&state);
        let command = match sample {
            Some(sample) if self.shares_sample => self.controller.command_at(t, sample, &measured),
            _ => self.controller.command(t, &measured),
        };
        let solver = self.controller.solver();
        if !command.iter().all(|c| c.is_finite()) {
            return Err(crate::Error::Infeasible(format!(
                "the controller returned a non-finite command {command:?} at t={t:?} s"
            )));
        }
        let Actuation { limited, applied, saturated, .. } = self.plant.actuate(command);
        let mode = self.controller.mode();
        let step = Step { t, state, measured, command, limited, applied, saturated, solver, mode };
        let errors = match (reference, sample) {
            (Some(_), Some(sample)) => {
                let errors = tracking_errors(&state, sample);
                if self.options.record {
                    self.tracked.push((*sample, errors));
                }
                Some(errors)
            }
            (Some(reference), None) => Some(pose_of_state(&state).error_to(&reference_pose_at(reference, t))),
            (None, _) => None,
        };
        let errors = errors.map(|e| e.map(|c| [c]));
        self.tally.add(
            t,
            &state.map(|c| [c]),
            &applied.map(|c| [c]),
            &[saturated],
            &[step.solver_failed()],
            errors.as_ref(),
        );
        if self.options.record {
            self.record.push(step);
        }
        if let (Some(goal), Some([tol_p, tol_h])) = (self.goal, self.options.stop_at_goal) {
            let [p, h] = pose_of_state(&state).error_to(&goal);
            if p <= tol_p && h <= tol_h && limited.iter().all(|c| c.abs() < AT_REST) {
                self.stopped = true;
                return Ok(false);
            }
        }
        if k == self.steps {
            return Ok(false);
        }
        // The last period is shortened so that the run ends at `duration`.
        self.state = advance(&state, applied, self.options.period.min(self.options.duration - t));
        Ok(true)
    }

    fn finish(self) -> ClosedLoop {
        let metrics = self.tally.metrics(0);
        ClosedLoop { steps: self.record, tracked: self.tracked, metrics, stopped_at_goal: self.stopped }
    }
}

/// The metrics of N runs side by side (one for a single run), summed period by period (in
/// order, so that they do not depend on whether the run keeps its record). Each run's values
/// are a lane of arrays, updated together in loops that vectorize; a run that ended is read
/// ([`Tally::metrics`]) when it ends, and what is added after does not matter.
struct Tally<const N: usize> {
    goal: Option<Pose>,
    tolerance: [f64; 2],
    period: f64,
    periods: usize,
    squared: [[f64; N]; 2],
    largest: [[f64; N]; 2],
    effort: [f64; N],
    saturated: [usize; N],
    solver_failures: [usize; N],
    last: [[f64; N]; 4],
    /// The time from which every period so far was within the goal tolerance (NaN: the last
    /// one was not).
    within_since: [f64; N],
}

impl<const N: usize> Tally<N> {
    fn new(goal: Option<Pose>, options: &ClosedLoopOptions) -> Self {
        Tally {
            goal,
            tolerance: options.stop_at_goal.unwrap_or([0.05, 0.05]),
            period: options.period,
            periods: 0,
            squared: [[0.0; N]; 2],
            largest: [[0.0; N]; 2],
            effort: [0.0; N],
            saturated: [0; N],
            solver_failures: [0; N],
            last: [[0.0; N]; 4],
            within_since: [f64::NAN; N],
        }
    }

    /// The period at t \[s\]: per run, the state at its start (component c of run i at
    /// `state[c][i]`), the motion input applied, whether a limit changed the command, whether
    /// the controller's optimization failed, the errors to the reference.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // a run is indexed in step across the arrays
    fn add(
        &mut self,
        t: f64,
        state: &[[f64; N]; 4],
        applied: &[[f64; N]; 2],
        saturated: &[bool; N],
        solver_failed: &[bool; N],
        errors: Option<&[[f64; N]; 2]>,
    ) {
        self.periods += 1;
        for i in 0..N {
            if let Some(errors) = errors {
                for c in 0..2 {
                    let e = errors[c][i];
                    self.squared[c][i] += e * e;
                    self.largest[c][i] = self.largest[c][i].max(e);
                }
            }
            self.effort[i] += (applied[0][i].powi(2) + applied[1][i].powi(2)) * self.period;
            self.saturated[i] += usize::from(saturated[i]);
            self.solver_failures[i] += usize::from(solver_failed[i]);
        }
        self.last = *state;
        let Some(goal) = self.goal else { return };
        // The error to the goal by its direct form, in a loop that vectorizes; by the general
        // one where that does not hold.
        let (mut distance, mut heading, mut direct) = ([0.0; N], [0.0; N], [true; N]);
        for i in 0..N {
            let [d, h];
            ([d, h], direct[i]) = Pose::new(state[0][i], state[1][i], state[2][i]).error_direct(&goal);
            (distance[i], heading[i]) = (d, h);
        }
        for i in (0..N).filter(|&i| !direct[i]) {
            [distance[i], heading[i]] = Pose::new(state[0][i], state[1][i], state[2][i]).error_to(&goal);
        }
        for i in 0..N {
            let within = (distance[i] <= self.tolerance[0]) & (heading[i] <= self.tolerance[1]);
            let since = self.within_since[i];
            self.within_since[i] = if !within {
                f64::NAN
            } else if since.is_nan() {
                t
            } else {
                since
            };
        }
    }

    /// The metrics of run i.
    fn metrics(&self, i: usize) -> Metrics {
        let n = self.periods as f64;
        let mut m = Metrics {
            rms_position_error: (self.squared[0][i] / n).sqrt(),
            rms_heading_error: (self.squared[1][i] / n).sqrt(),
            max_position_error: self.largest[0][i],
            max_heading_error: self.largest[1][i],
            time_to_goal: f64::NAN,
            control_effort: self.effort[i],
            saturated_fraction: self.saturated[i] as f64 / n,
            solver_failures: self.solver_failures[i],
            ..Metrics::default()
        };
        if let Some(goal) = self.goal {
            let last = Pose::new(self.last[0][i], self.last[1][i], self.last[2][i]);
            [m.final_position_error, m.final_heading_error] = last.error_to(&goal);
            m.time_to_goal = self.within_since[i];
        }
        m
    }
}

/// The distance \[m\] and the |wrapped heading difference| \[rad\] from a state to a reference
/// sample.
pub fn tracking_errors(state: &ExtendedState, reference: &Sample) -> [f64; 2] {
    pose_of_state(state).error_to(&pose_of(reference))
}
