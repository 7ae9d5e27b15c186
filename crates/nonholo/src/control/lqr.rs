//! Linearization along the reference and time-varying LQR.
//!
//! With the robot's pose in the reference's frame, e = (e_x, e_y, e_θ), and the input
//! deviation δu = (V − V_d, ω − ω_d), the error dynamics linearized along the reference are
//! ė_x = ω_d e_y + δV, ė_y = −ω_d e_x + V_d e_θ, ė_θ = δω (Siciliano et al. 2010, §11.6.2).
//! Discretized at the control period, a backward Riccati recursion over the whole reference
//! gives the gain schedule K_k; the command is u = u_d − K_k e.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Matrix3x2, Vector3};

use super::{frame_of, pose_of_state, reference_at, Controller, Reference, TrackerKind};
use crate::error::{Error, Result};
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Kind, Preset, Search, Settings, Value, Values};
use crate::trajectory::Sample;

/// One explicit-Euler step `dt` \[s\] of the tracking error's nonlinear dynamics along a reference
/// moving at V_d [m/s], ω_d [rad/s], ė_x = ω_d e_y + (V_d + δV) cos e_θ − V_d,
/// ė_y = −ω_d e_x + (V_d + δV) sin e_θ, ė_θ = δω, at the error `e` and input deviation `du`:
/// the next error and the Jacobians A = ∂e_{k+1}/∂e_k, B = ∂e_{k+1}/∂δu_k there.
pub fn error_step(
    v_d: f64,
    omega_d: f64,
    dt: f64,
    e: [f64; 3],
    du: [f64; 2],
) -> (Vector3<f64>, Matrix3<f64>, Matrix3x2<f64>) {
    let v = v_d + du[0];
    let (sin, cos) = libm::sincos(e[2]);
    let next = Vector3::new(
        e[0] + dt * (omega_d * e[1] + v * cos - v_d),
        e[1] + dt * (-omega_d * e[0] + v * sin),
        e[2] + dt * du[1],
    );
    let a = Matrix3::new(1.0, omega_d * dt, -v * sin * dt, -omega_d * dt, 1.0, v * cos * dt, 0.0, 0.0, 1.0);
    let b = Matrix3x2::new(cos * dt, 0.0, sin * dt, 0.0, 0.0, dt);
    (next, a, b)
}

/// The error dynamics e_{k+1} = A e_k + B δu_k linearized along the reference (at e = 0,
/// δu = 0) over one step `dt` \[s\] at V_d [m/s], ω_d [rad/s].
pub fn error_dynamics(v_d: f64, omega_d: f64, dt: f64) -> (Matrix3<f64>, Matrix3x2<f64>) {
    let (_, a, b) = error_step(v_d, omega_d, dt, [0.0; 3], [0.0; 2]);
    (a, b)
}

/// The tracking error (e_x, e_y, e_θ): the robot's pose in the reference's frame.
pub fn tracking_error(reference: &Sample, state: &ExtendedState) -> Vector3<f64> {
    let e = frame_of(reference).express(&pose_of_state(state));
    Vector3::new(e.x, e.y, e.theta)
}

/// Weights of the quadratic cost Σ eᵀQe + δuᵀRδu (diagonal), and the control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// Q diagonal on (e_x \[m\], e_y \[m\], e_θ \[rad\]).
    pub q: [f64; 3],
    /// R diagonal on (δV [m/s], δω [rad/s]).
    pub r: [f64; 2],
    /// Control period \[s\] at which the gains are scheduled.
    pub period: f64,
}

/// Q's default, and the ranges a tuner searches for it.
pub(crate) const Q: &[f64] = &[10.0, 10.0, 1.0];
pub(crate) const SEARCH_Q: &[Search] = &[Search::log(0.1, 1000.0), Search::log(0.1, 1000.0), Search::log(0.01, 100.0)];
/// Q, the diagonal on (e_x, e_y, e_θ), with its default and searched ranges.
pub(crate) const Q_FIELD: Field = Field::new(
    "q",
    "",
    Kind::Gains { len: 3 },
    Preset::Reals(Q),
    "diagonal of Q on the errors (e_x [m], e_y [m], e_theta [rad])",
)
.searched(SEARCH_Q);
/// R, the diagonal on (δV, δω), its default given.
pub(crate) const fn r_field(default: &'static [f64], search: &'static [Search]) -> Field {
    Field::new(
        "r",
        "",
        Kind::Gains { len: 2 },
        Preset::Reals(default),
        "diagonal of R on the input corrections (dV [m/s], domega [rad/s])",
    )
    .searched(search)
}

impl Settings for LqrWeights {
    const FIELDS: &'static [Field] = &[
        Q_FIELD,
        r_field(&[1.0, 1.0], &[Search::log(0.01, 100.0), Search::log(0.01, 100.0)]),
        Field::gain("period", "s", 0.02, "control period the gains are scheduled at")
            .of_kind(Kind::Positive)
            .at_run_period(),
    ];

    fn from_values(values: &Values) -> Self {
        LqrWeights { q: values.reals("q"), r: values.reals("r"), period: values.real("period") }
    }

    fn to_list(&self) -> Vec<Value> {
        vec![Value::Reals(self.q.to_vec()), Value::Reals(self.r.to_vec()), Value::Real(self.period)]
    }
}

impl Default for LqrWeights {
    fn default() -> Self {
        Self::defaults()
    }
}

/// The LQR tracker in [`super::TRACKERS`].
pub const TRACKER: TrackerKind = TrackerKind {
    name: "lqr",
    summary: "time-varying LQR on the error dynamics linearized along the reference",
    fields: LqrWeights::FIELDS,
    build: |reference, values, robot| Ok(Box::new(LqrTracker::new(reference, LqrWeights::from_values(values), robot)?)),
};

/// Time-varying LQR tracker.
pub struct LqrTracker {
    reference: Reference,
    period: f64,
    gains: Vec<Matrix2x3<f64>>,
    robot: Robot,
}

impl LqrTracker {
    /// Computes the gain schedule along `reference` (weights > 0, period > 0 \[s\]) for `robot`.
    pub fn new(reference: Reference, weights: LqrWeights, robot: Robot) -> Result<Self> {
        robot.validate()?;
        weights.values()?;
        let period = weights.period;
        // The gains depend on Q and R only up to a common factor: scaled so that the largest
        // weight is 1, weights near the ends of the floats give the same gains without overflow.
        let scale = weights.q.iter().chain(&weights.r).fold(0.0f64, |m, &w| m.max(w));
        let q = Matrix3::from_diagonal(&Vector3::from(weights.q.map(|w| w / scale)));
        let r = Matrix2::new(weights.r[0] / scale, 0.0, 0.0, weights.r[1] / scale);
        let steps = crate::error::steps("period", period, reference.duration())? + 1;
        let mut gains = vec![Matrix2x3::zeros(); steps];
        let mut p = q;
        for k in (0..steps).rev() {
            let s = reference_at(reference.as_ref(), k as f64 * period);
            let (a, b) = error_dynamics(s.v, s.omega, period);
            let bt_p = b.transpose() * p;
            // R + BᵀPB is positive definite (R > 0): the inverse exists.
            let k_gain = (r + bt_p * b).try_inverse().unwrap_or_else(Matrix2::zeros) * bt_p * a;
            p = q + a.transpose() * p * (a - b * k_gain);
            p = 0.5 * (p + p.transpose());
            gains[k] = k_gain;
        }
        if let Some(k) = gains.iter().position(|g| !g.iter().all(|v| v.is_finite())) {
            return Err(Error::InvalidInput {
                name: "q, r".into(),
                value: format!("{:?}, {:?}", weights.q, weights.r),
                allowed: format!(
                    "weights whose ratios give finite gains (the gain at t={:?} s is not finite)",
                    k as f64 * period
                ),
            });
        }
        Ok(LqrTracker { reference, period, gains, robot })
    }

    /// The gain K at time t \[s\].
    pub fn gain_at(&self, t: f64) -> Matrix2x3<f64> {
        let k = ((t.max(0.0) / self.period) as usize).min(self.gains.len() - 1);
        self.gains[k]
    }

    /// The law, unbounded: u = u_d − K e at the measured state and time t, `s` the
    /// reference's sample at t.
    pub fn unbounded(&self, t: f64, s: &Sample, state: &ExtendedState) -> [f64; 2] {
        let du = -self.gain_at(t) * tracking_error(s, state);
        [s.v + du[0], s.omega + du[1]]
    }
}

impl Controller for LqrTracker {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        self.command_at(t, &reference_at(self.reference.as_ref(), t), state)
    }

    fn command_at(&mut self, t: f64, sample: &Sample, state: &ExtendedState) -> [f64; 2] {
        self.robot.saturate(self.unbounded(t, sample, state))
    }

    fn sampled(&self) -> Option<&Reference> {
        Some(&self.reference)
    }

    fn law(&self, t: f64, state: &ExtendedState) -> Option<[f64; 2]> {
        Some(self.unbounded(t, &reference_at(self.reference.as_ref(), t), state))
    }

    fn reset(&mut self) {}

    fn robot(&self) -> &Robot {
        &self.robot
    }
}
