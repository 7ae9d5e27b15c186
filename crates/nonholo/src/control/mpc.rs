//! Linear time-varying model predictive control: over a horizon of N control periods, the
//! error dynamics linearized along the reference ([`super::lqr::error_dynamics`]),
//! e_{k+1} = A_k e_k + B_k δu_k, and the quadratic program min Σ eᵀQe + δuᵀRδu subject to the
//! robot's |V| ≤ v_max, |ω| ≤ omega_max and rate bounds |ΔV| ≤ a_max·dt, |Δω| ≤ omega_dot_max·dt
//! (each where finite); the first input is applied (receding horizon).
//!
//! With `nonlinear`, the model is the error's nonlinear dynamics itself: each tick makes one
//! Gauss–Newton step of the nonlinear program (real-time iteration, Diehl, Bock & Schlöder
//! 2005), linearized at the previous tick's plan shifted by the time elapsed, rather than at the
//! reference; far from the reference (a large heading error) the linearization there is poor.
//!
//! The QP keeps its stages (`stage_qp.rs`): an interior point whose Newton steps are
//! Riccati recursions along the horizon, so that a tick's cost grows linearly in N and
//! allocates nothing.
//!
//! On a robot's computer a tick has a budget: the solver stops at `max_iterations` or after
//! `time_limit` seconds. A tick stopped by its budget applies the plan its iterations reached
//! (an interior point's iterate: a few iterations already track nearly as well as the optimum);
//! one whose QP is infeasible, or stopped before any iteration, applies the last plan's input
//! for that time, shifted by the steps elapsed since it was made (the reference's inputs once
//! that plan is used up). Every command is within the robot, and [`Controller::solver`] says
//! how the tick's QP ended, with its iterations.

use nalgebra::{Vector2, Vector3};

use super::lqr::{error_step, tracking_error};
use super::lqr::{r_field, Q_FIELD};
use super::stage_qp::StageQp;
use super::{reference_at, Controller, Reference, SolverStatus, SolverTick, TrackerKind};
use crate::error::Result;
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Kind, Preset, Search, Settings, Value, Values};

/// The longest horizon \[control periods\].
pub const MAX_HORIZON: usize = 1000;

/// Settings of the MPC tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSettings {
    /// Horizon N in 1..=[`MAX_HORIZON`] [control periods].
    pub horizon: usize,
    /// Prediction step \[s\]; the rate bounds hold per step. Best equal to the period the
    /// tracker runs at (the navigator keeps this, longer, step for a longer preview).
    pub period: f64,
    /// Q diagonal on (e_x \[m\], e_y \[m\], e_θ \[rad\]).
    pub q: [f64; 3],
    /// R diagonal on (δV, δω).
    pub r: [f64; 2],
    /// Whether to predict with the nonlinear error dynamics (real-time iteration) instead of
    /// their linearization along the reference.
    pub nonlinear: bool,
    /// Interior-point iterations a tick may take, at least 1 (8 to 16 solve a tick at horizon
    /// 20 with rate bounds; at most 33 did on the tests' robots with bounds from 0.01 to 1e6
    /// and weights from 1e-4 to 1e4).
    pub max_iterations: usize,
    /// Time a tick's QP may take \[s\] (infinite: no limit). A finite limit makes a run depend
    /// on the machine it runs on.
    pub time_limit: f64,
}

impl Settings for MpcSettings {
    const FIELDS: &'static [Field] = &[
        Field::new(
            "horizon",
            "control periods",
            Kind::Count { min: 1, max: MAX_HORIZON },
            Preset::Count(10),
            "horizon N of the prediction",
        )
        .searched(&[Search::linear(5.0, 30.0)]),
        Field::gain("period", "s", 0.05, "prediction step; the rate bounds hold per step").of_kind(Kind::Positive),
        Q_FIELD,
        r_field(&[0.1, 0.1], &[Search::log(0.01, 10.0), Search::log(0.01, 10.0)]),
        Field::new(
            "nonlinear",
            "",
            Kind::Flag,
            Preset::Flag(false),
            "predict with the nonlinear error dynamics (real-time iteration)",
        ),
        Field::new(
            "max_iterations",
            "iterations",
            Kind::Count { min: 1, max: usize::MAX },
            Preset::Count(100),
            "interior-point iterations a tick may take",
        ),
        Field::gain("time_limit", "s", f64::INFINITY, "time a tick's QP may take (inf: no limit)")
            .of_kind(Kind::PositiveOrInfinite),
    ];

    fn from_values(values: &Values) -> Self {
        MpcSettings {
            horizon: values.count("horizon"),
            period: values.real("period"),
            q: values.reals("q"),
            r: values.reals("r"),
            nonlinear: values.flag("nonlinear"),
            max_iterations: values.count("max_iterations"),
            time_limit: values.real("time_limit"),
        }
    }

    fn to_list(&self) -> Vec<Value> {
        vec![
            Value::Count(self.horizon),
            Value::Real(self.period),
            Value::Reals(self.q.to_vec()),
            Value::Reals(self.r.to_vec()),
            Value::Flag(self.nonlinear),
            Value::Count(self.max_iterations),
            Value::Real(self.time_limit),
        ]
    }
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self::defaults()
    }
}

/// The MPC tracker in [`super::TRACKERS`].
pub const TRACKER: TrackerKind = TrackerKind {
    name: "mpc",
    summary: "model predictive control by an interior point with Riccati steps, linear or nonlinear (RTI)",
    fields: MpcSettings::FIELDS,
    build: |reference, values, robot| {
        Ok(Box::new(MpcTracker::new(reference, MpcSettings::from_values(values), robot)?))
    },
};

/// The MPC tracker.
pub struct MpcTracker {
    reference: Reference,
    settings: MpcSettings,
    robot: Robot,
    qp: StageQp,
    /// The previous command and its time [s].
    previous: Option<(f64, [f64; 2])>,
    /// The last plan (δu_k, e_{k+1}), solved or reached within the budget, and its time [s]:
    /// the nonlinear prediction is linearized there, and a tick whose QP gives no plan applies
    /// it.
    planned_time: Option<f64>,
    planned: Vec<[f64; 5]>,
    /// The last tick's QP.
    tick: Option<SolverTick>,
}

impl MpcTracker {
    /// An MPC tracker of `reference` for `robot`, whose bounds on V, ω and their rates it plans
    /// within.
    pub fn new(reference: Reference, settings: MpcSettings, robot: Robot) -> Result<Self> {
        settings.values()?;
        robot.validate()?;
        let n = settings.horizon;
        Ok(MpcTracker {
            reference,
            settings,
            robot,
            qp: StageQp::new(n, settings.q, settings.r),
            previous: None,
            planned_time: None,
            planned: vec![[0.0; 5]; n],
            tick: None,
        })
    }

    /// Step k of the last plan seen from time t: shifted by the steps elapsed since it was
    /// made, `None` once the shift passes its end or without a plan.
    fn planned(&self, t: f64, k: usize) -> Option<[f64; 5]> {
        let shift = ((t - self.planned_time?) / self.settings.period).round().max(0.0) as usize;
        (shift < self.planned.len()).then(|| self.planned[(k + shift).min(self.planned.len() - 1)])
    }

    /// The point the prediction is linearized at for step k, (e_k, δu_k): zero (the
    /// reference) for the linear model; for the nonlinear one, the last plan seen from t
    /// (its last step repeated), from the measured error e0.
    fn linearization(&self, t: f64, k: usize, e0: &Vector3<f64>) -> ([f64; 3], [f64; 2]) {
        let planned = |j: usize| self.planned(t, j).filter(|_| self.settings.nonlinear);
        let Some(step) = planned(k) else {
            return ([0.0; 3], [0.0; 2]);
        };
        let e = match k.checked_sub(1).and_then(planned) {
            Some(before) => [before[2], before[3], before[4]],
            None => [e0[0], e0[1], e0[2]],
        };
        (e, [step[0], step[1]])
    }

    /// Writes the QP for the error e0 at time t, the first command at most the rates times
    /// `elapsed` \[s\] from `previous`, the later ones the rates times the step. A previous
    /// command outside the bounds (a robot started faster than v_max) counts as clamped into
    /// them: its actuators bring it within them at once ([`Robot::limit`]: the rates give way to
    /// the bounds), and the QP stays feasible.
    fn build(&mut self, t: f64, e0: &Vector3<f64>, previous: [f64; 2], elapsed: f64) {
        let s = self.settings;
        let dt = s.period;
        let robot = self.robot;
        let limit = [robot.v_max, robot.omega_max];
        let mut before = [previous[0].clamp(-limit[0], limit[0]), previous[1].clamp(-limit[1], limit[1])];
        for k in 0..s.horizon {
            let r = reference_at(self.reference.as_ref(), t + k as f64 * dt);
            // e_{k+1} ≈ next + A (e_k − ē_k) + B (δu_k − δū_k) at the linearization point.
            let (e_bar, du_bar) = self.linearization(t, k, e0);
            let (next, a, b) = error_step(r.v, r.omega, dt, e_bar, du_bar);
            let stage = &mut self.qp.stages[k];
            stage.a = a;
            stage.b = b;
            stage.c = next - a * Vector3::from(e_bar) - b * Vector2::from(du_bar);
            // Bounds on u_k = u_d + δu_k, and the rates on u_k − u_{k−1} =
            // (u_d,k + δu_k) − (u_d,k−1 + δu_{k−1}), against the previous command at k = 0.
            let ud = [r.v, r.omega];
            let step = if k == 0 { elapsed } else { dt };
            let rate = [robot.a_max * step, robot.omega_dot_max * step];
            for i in 0..2 {
                stage.bounds[i] = [-limit[i] - ud[i], limit[i] - ud[i]];
                stage.rates[i] = [-rate[i] - (ud[i] - before[i]), rate[i] - (ud[i] - before[i])];
            }
            before = ud;
        }
    }

    /// The last plan (empty before one; [`Controller::solver`] says how the last tick's QP
    /// ended): per step k of the horizon, the input deviation δu_k (δV, δω) and the predicted
    /// error e_{k+1} (e_x, e_y, e_θ) it leads to.
    pub fn plan(&self) -> &[[f64; 5]] {
        if self.planned_time.is_some() {
            &self.planned
        } else {
            &[]
        }
    }
}

impl Controller for MpcTracker {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let s = reference_at(self.reference.as_ref(), t);
        let e0 = tracking_error(&s, state);
        // The rate bound of the first command is over the time since the previous one (the
        // control period, which may differ from the prediction step).
        let (previous, elapsed) = match self.previous {
            Some((t0, command)) if t > t0 => (command, t - t0),
            _ => ([state[3], s.omega], self.settings.period),
        };
        self.build(t, &e0, previous, elapsed);
        let tick = self.qp.solve(&e0, self.settings.max_iterations, self.settings.time_limit);
        self.tick = Some(tick);
        let within_budget = matches!(tick.status, SolverStatus::MaxIterations | SolverStatus::MaxTime);
        if tick.solved() || (within_budget && tick.iterations > 0) {
            for (step, (du, e)) in self.planned.iter_mut().zip(self.qp.solution()) {
                *step = [du[0], du[1], e[0], e[1], e[2]];
            }
            self.planned_time = Some(t);
        }
        let du = self.planned(t, 0).map_or([0.0; 2], |step| [step[0], step[1]]);
        let command = [s.v + du[0], s.omega + du[1]];
        // Exactly within the robot (the solver meets the constraints to its tolerance only).
        let command = self.robot.limit(command, previous, elapsed);
        self.previous = Some((t, command));
        command
    }

    fn reset(&mut self) {
        self.previous = None;
        self.planned_time = None;
        self.tick = None;
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn solver(&self) -> Option<SolverTick> {
        self.tick
    }
}
