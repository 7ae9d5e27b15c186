//! Flatness-based dynamic feedback linearization of the extended unicycle (Levine 2009; the
//! lecture): w = z̈_d + k_p(z_d − z) + k_d(ż_d − ż) per axis, [a, ω] = J⁻¹w with
//! J = [[cos θ, −V sin θ], [sin θ, V cos θ]], and V integrated.

use super::{reference_at, Controller, LaneGains, LaneLaw, Reference, TrackerKind};
use crate::elementary::sincos;
use crate::error::{gain, Error, Result};
use crate::model::ExtendedState;
use crate::robot::{Robot, AT_REST};
use crate::settings::{Field, Search, Settings, Value, Values};
use crate::trajectory::Sample;

/// Gains of the flatness tracker: proportional (kpx, kpy) [1/s²] and derivative (kdx, kdy)
/// [1/s] per axis of the error dynamics ë + k_d ė + k_p e = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatnessGains {
    /// Position gain on x [1/s²].
    pub kpx: f64,
    /// Velocity gain on x [1/s].
    pub kdx: f64,
    /// Position gain on y [1/s²].
    pub kpy: f64,
    /// Velocity gain on y [1/s].
    pub kdy: f64,
}

impl FlatnessGains {
    /// Gains placing both axes' poles at damping ratio ζ and natural frequency ω_n [rad/s]:
    /// k_p = ω_n², k_d = 2ζω_n.
    pub fn from_damping(zeta: f64, omega_n: f64) -> Result<Self> {
        gain("zeta", zeta)?;
        // k_p = ω_n² and k_d = 2ζω_n are gains: at most 1e100, so ω_n at most 1e50.
        let largest = crate::error::LARGEST.sqrt();
        if omega_n.is_finite() && omega_n > largest {
            return Err(crate::Error::invalid("omega_n", omega_n, format!("<= {largest:e} [rad/s] (k_p = omega_n^2)")));
        }
        gain("omega_n", omega_n)?;
        if 2.0 * zeta * omega_n > crate::error::LARGEST {
            return Err(crate::Error::invalid(
                "zeta",
                zeta,
                format!("<= {:e} (k_d = 2 zeta omega_n)", crate::error::LARGEST / (2.0 * omega_n)),
            ));
        }
        let (kp, kd) = (omega_n * omega_n, 2.0 * zeta * omega_n);
        Ok(FlatnessGains { kpx: kp, kdx: kd, kpy: kp, kdy: kd })
    }

    /// The virtual input w and the bounded inputs (a, ω) of `robot` at `state`.
    #[inline(always)]
    fn linearization(
        &self,
        robot: &Robot,
        s: &Sample,
        state: &ExtendedState,
        (sin, cos): (f64, f64),
    ) -> ([f64; 2], [f64; 2]) {
        let [x, y, _, v] = *state;
        let w1 = s.xdd + self.kpx * (s.x - x) + self.kdx * (s.xd - v * cos);
        let w2 = s.ydd + self.kpy * (s.y - y) + self.kdy * (s.yd - v * sin);
        let (a_max, omega_max) = (robot.a_max, robot.omega_max);
        let a = (cos * w1 + sin * w2).clamp(-a_max, a_max);
        let lateral = -sin * w1 + cos * w2;
        let omega = (lateral / inverted_speed(robot, v, s.v)).clamp(-omega_max, omega_max);
        ([w1, w2], [a, omega])
    }
}

/// k_p = ω_n² = 2.25 and k_d = 2ζω_n = 3 (ζ = 1, ω_n = 1.5 rad/s) on both axes.
const KP: f64 = 2.25;
const KD: f64 = 3.0;
const SEARCH_KP: &[Search] = &[Search::log(0.1, 36.0)];
const SEARCH_KD: &[Search] = &[Search::log(0.3, 24.0)];

impl Settings for FlatnessGains {
    const FIELDS: &'static [Field] = &[
        Field::gain("kpx", "1/s^2", KP, "position gain on x").searched(SEARCH_KP),
        Field::gain("kdx", "1/s", KD, "velocity gain on x").searched(SEARCH_KD),
        Field::gain("kpy", "1/s^2", KP, "position gain on y").searched(SEARCH_KP),
        Field::gain("kdy", "1/s", KD, "velocity gain on y").searched(SEARCH_KD),
    ];

    fn from_values(values: &Values) -> Self {
        let [kpx, kdx, kpy, kdy] = ["kpx", "kdx", "kpy", "kdy"].map(|name| values.real(name));
        FlatnessGains { kpx, kdx, kpy, kdy }
    }

    fn to_list(&self) -> Vec<Value> {
        [self.kpx, self.kdx, self.kpy, self.kdy].map(Value::Real).to_vec()
    }
}

/// The flatness tracker in [`super::TRACKERS`].
pub const TRACKER: TrackerKind = TrackerKind {
    name: "flatness",
    summary: "flatness-based dynamic feedback linearization (Levine 2009; the lecture)",
    fields: FlatnessGains::FIELDS,
    build: |reference, values, robot| {
        Ok(Box::new(FlatnessTracker::new(reference, FlatnessGains::from_values(values), robot)?))
    },
};

/// The fraction of v_max below which the speed in J is held away from 0, on a robot slower
/// than [`AT_REST`] / LOW_SPEED.
pub const LOW_SPEED: f64 = 0.05;

/// The speed J is inverted at: the measured V where |V| is at least the floor (the lesser of
/// [`AT_REST`] and LOW_SPEED·v_max), else ± the floor with the sign of V, and at V = 0 with
/// the reference's direction (forward where the reference is at rest).
#[inline(always)]
pub fn inverted_speed(robot: &Robot, v: f64, reference_v: f64) -> f64 {
    let floor = AT_REST.min(LOW_SPEED * robot.v_max);
    if v.abs() >= floor {
        v
    } else if v != 0.0 {
        floor.copysign(v)
    } else {
        floor.copysign(if reference_v < 0.0 { -1.0 } else { 1.0 })
    }
}

/// The tracker's command before the robot's saturation: the speed ξ integrated by a over `dt`
/// \[s\] and clipped to ±v_max, and ω (see [`FlatnessTracker`]).
impl LaneGains for FlatnessGains {
    #[inline(always)]
    fn unbounded(
        &self,
        robot: &Robot,
        s: &Sample,
        state: &ExtendedState,
        sincos: (f64, f64),
        xi: f64,
        dt: f64,
    ) -> [f64; 2] {
        let (_, [a, omega]) = self.linearization(robot, s, state, sincos);
        [(xi + a * dt).clamp(-robot.v_max, robot.v_max), omega]
    }
}

impl Default for FlatnessGains {
    /// ζ = 1, ω_n = 1.5 rad/s.
    fn default() -> Self {
        Self::defaults()
    }
}

/// The flatness tracker, built for a robot.
///
/// The inputs are bounded by the robot: |a| ≤ a_max, |ω| ≤ omega_max. Within them, (a, ω) is
/// the bounded input whose acceleration J·(a, ω) lies nearest the virtual input w: a = w∥ =
/// cos θ·w1 + sin θ·w2 clipped, and ω = w⊥/V (w⊥ = −sin θ·w1 + cos θ·w2) clipped to
/// ±omega_max. This is J⁻¹w wherever that is within the bounds, forward and in reverse
/// (det J = V ≠ 0 either way). J is singular only at V = 0: below a floor (the lesser of
/// [`AT_REST`] and [`LOW_SPEED`]·v_max) the speed in J is held at ± the floor with the sign
/// of V (at V = 0, the reference's direction: see [`inverted_speed`]), so that ω stays finite
/// and of the sign that turns w⊥ into lateral acceleration; the lateral acceleration V·ω the
/// robot can make there is small anyway.
///
/// The compensator's state is the commanded speed ξ, integrated as ξ += a·Δt (Δt the time
/// since the previous call; ξ starts at the measured speed) and held within the robot's
/// bounds (V and the wheel speeds), so that it cannot wind up against them.
pub struct FlatnessTracker {
    reference: Reference,
    gains: FlatnessGains,
    robot: Robot,
    speed: Option<(f64, f64)>,
}

impl FlatnessTracker {
    /// A tracker of `reference` with `gains` for `robot`, whose omega_max must be finite (at
    /// rest det J = V vanishes, and only omega_max bounds the turn).
    pub fn new(reference: Reference, gains: FlatnessGains, robot: Robot) -> Result<Self> {
        gains.values()?;
        robot.validate()?;
        if !robot.omega_max.is_finite() {
            let why =
                "finite [rad/s] for the flatness tracker (det J = V vanishes at rest: only omega_max bounds the turn)";
            return Err(Error::invalid("omega_max", robot.omega_max, why));
        }
        Ok(FlatnessTracker { reference, gains, robot, speed: None })
    }

    /// The virtual input w and the bounded inputs (a, ω) at the measured state, `s` the
    /// reference's sample.
    pub fn linearization(&self, s: &Sample, state: &ExtendedState) -> ([f64; 2], [f64; 2]) {
        self.gains.linearization(&self.robot, s, state, sincos(state[2]))
    }
}

impl Controller for FlatnessTracker {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        self.command_at(t, &reference_at(self.reference.as_ref(), t), state)
    }

    fn command_at(&mut self, t: f64, sample: &Sample, state: &ExtendedState) -> [f64; 2] {
        let (previous_t, xi) = self.speed.unwrap_or((t, state[3]));
        let dt = (t - previous_t).max(0.0);
        let command = self.robot.saturate(self.gains.unbounded(&self.robot, sample, state, sincos(state[2]), xi, dt));
        self.speed = Some((t, command[0]));
        command
    }

    fn reset(&mut self) {
        self.speed = None;
    }

    fn lane_law(&self) -> Option<LaneLaw> {
        Some(LaneLaw::Flatness(self.gains))
    }

    fn sampled(&self) -> Option<&Reference> {
        Some(&self.reference)
    }

    fn law(&self, t: f64, state: &ExtendedState) -> Option<[f64; 2]> {
        Some(self.linearization(&reference_at(self.reference.as_ref(), t), state).1)
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }
}
