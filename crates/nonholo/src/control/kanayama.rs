//! The nonlinear Lyapunov tracking law of Kanayama, Kimura, Miyazaki and Noguchi (1990), "A
//! stable tracking control method for an autonomous mobile robot": with the error
//! (e_x, e_y, e_θ) of the reference in the robot frame,
//! V = V_d cos e_θ + k_x e_x, ω = ω_d + V_d (k_y e_y + k_θ sin e_θ).

use super::{reference_at, Controller, LaneGains, LaneLaw, Reference, TrackerKind};
use crate::elementary::sincos;
use crate::error::Result;
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Search, Settings, Value, Values};
use crate::trajectory::Sample;

/// Gains of the Kanayama law: k_x [1/s] on the longitudinal error, k_y [1/m²] on the lateral
/// error, k_θ [1/m] on the heading error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KanayamaGains {
    /// Longitudinal gain [1/s].
    pub kx: f64,
    /// Lateral gain [1/m²].
    pub ky: f64,
    /// Heading gain [1/m].
    pub ktheta: f64,
}

impl KanayamaGains {
    /// The law, unbounded, at the measured state, given (sin θ, cos θ) of its heading, and the
    /// reference's sample `s`. V_d cos e_θ and V_d sin e_θ are the reference's velocity
    /// (ẋ_d, ẏ_d) = V_d (cos θ_d, sin θ_d) in the robot frame, which needs no angle: one sincos
    /// (the robot's heading) per tick, not two.
    #[inline(always)]
    pub fn law(&self, s: &Sample, state: &ExtendedState, (sin, cos): (f64, f64)) -> [f64; 2] {
        let (dx, dy) = (s.x - state[0], s.y - state[1]);
        let (ex, ey) = (cos * dx + sin * dy, -sin * dx + cos * dy);
        let (v_cos, v_sin) = (cos * s.xd + sin * s.yd, cos * s.yd - sin * s.xd);
        [v_cos + self.kx * ex, s.omega + self.ky * s.v * ey + self.ktheta * v_sin]
    }
}

impl LaneGains for KanayamaGains {
    #[inline(always)]
    fn unbounded(&self, _: &Robot, s: &Sample, state: &ExtendedState, sincos: (f64, f64), _: f64, _: f64) -> [f64; 2] {
        self.law(s, state, sincos)
    }
}

impl Settings for KanayamaGains {
    const FIELDS: &'static [Field] = &[
        Field::gain("kx", "1/s", 1.0, "gain on the longitudinal error").searched(&[Search::log(0.1, 10.0)]),
        Field::gain("ky", "1/m^2", 4.0, "gain on the lateral error").searched(&[Search::log(0.5, 50.0)]),
        Field::gain("ktheta", "1/m", 2.0, "gain on the heading error").searched(&[Search::log(0.2, 20.0)]),
    ];

    fn from_values(values: &Values) -> Self {
        KanayamaGains { kx: values.real("kx"), ky: values.real("ky"), ktheta: values.real("ktheta") }
    }

    fn to_list(&self) -> Vec<Value> {
        vec![Value::Real(self.kx), Value::Real(self.ky), Value::Real(self.ktheta)]
    }
}

impl Default for KanayamaGains {
    fn default() -> Self {
        Self::defaults()
    }
}

/// The Kanayama tracker in [`super::TRACKERS`].
pub const TRACKER: TrackerKind = TrackerKind {
    name: "kanayama",
    summary: "Kanayama et al. (1990) nonlinear Lyapunov tracking law",
    fields: KanayamaGains::FIELDS,
    build: |reference, values, robot| {
        Ok(Box::new(KanayamaTracker::new(reference, KanayamaGains::from_values(values), robot)?))
    },
};

/// The Kanayama tracker.
pub struct KanayamaTracker {
    reference: Reference,
    gains: KanayamaGains,
    robot: Robot,
}

impl KanayamaTracker {
    /// A tracker of `reference` with `gains` (each > 0) for `robot`.
    pub fn new(reference: Reference, gains: KanayamaGains, robot: Robot) -> Result<Self> {
        gains.values()?;
        robot.validate()?;
        Ok(KanayamaTracker { reference, gains, robot })
    }

    /// The law, unbounded, at the measured state and the reference's sample `s`.
    pub fn unbounded(&self, s: &Sample, state: &ExtendedState) -> [f64; 2] {
        self.gains.law(s, state, sincos(state[2]))
    }
}

impl Controller for KanayamaTracker {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        self.command_at(t, &reference_at(self.reference.as_ref(), t), state)
    }

    fn command_at(&mut self, _t: f64, sample: &Sample, state: &ExtendedState) -> [f64; 2] {
        self.robot.saturate(self.unbounded(sample, state))
    }

    fn sampled(&self) -> Option<&Reference> {
        Some(&self.reference)
    }

    fn law(&self, t: f64, state: &ExtendedState) -> Option<[f64; 2]> {
        Some(self.unbounded(&reference_at(self.reference.as_ref(), t), state))
    }

    fn reset(&mut self) {}

    fn lane_law(&self) -> Option<LaneLaw> {
        Some(LaneLaw::Kanayama(self.gains))
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }
}
