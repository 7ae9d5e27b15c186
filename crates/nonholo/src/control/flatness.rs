//! Flatness-based dynamic feedback linearization of the extended unicycle (Levine 2009; the
//! lecture): w = z̈_d + k_p(z_d − z) + k_d(ż_d − ż) per axis, [a, ω] = J⁻¹w with
//! J = [[cos θ, −V sin θ], [sin θ, V cos θ]], and V integrated.

use super::{gain, reference_at, Controller, Reference};
use crate::error::{positive, Result};
use crate::model::ExtendedState;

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
        gain("omega_n", omega_n)?;
        let (kp, kd) = (omega_n * omega_n, 2.0 * zeta * omega_n);
        Ok(FlatnessGains { kpx: kp, kdx: kd, kpy: kp, kdy: kd })
    }

    fn validate(&self) -> Result<()> {
        gain("kpx", self.kpx)?;
        gain("kdx", self.kdx)?;
        gain("kpy", self.kpy)?;
        gain("kdy", self.kdy)?;
        Ok(())
    }
}

impl Default for FlatnessGains {
    /// ζ = 1, ω_n = 1 rad/s.
    fn default() -> Self {
        FlatnessGains { kpx: 1.0, kdx: 2.0, kpy: 1.0, kdy: 2.0 }
    }
}

/// The flatness tracker.
///
/// Low speed: det J = V vanishes at rest. Below `v_min` the turn command is computed with
/// |V| = v_min in J⁻¹, so that |ω| ≤ |w|/v_min; a = cos θ·w1 + sin θ·w2 is regular and is
/// used as is. Starting at rest the robot first accelerates along its heading and turns as
/// it gains speed.
///
/// The compensator's state is the commanded speed ξ, integrated as ξ += a·Δt (Δt the time
/// since the previous call; ξ starts at the measured speed). It is clamped to ±v_max, the
/// actuator's bound, so that a saturated actuator cannot wind it up.
pub struct FlatnessTracker {
    reference: Reference,
    gains: FlatnessGains,
    v_min: f64,
    v_max: f64,
    speed: Option<(f64, f64)>,
}

impl FlatnessTracker {
    /// The default v_min [m/s].
    pub const DEFAULT_V_MIN: f64 = 0.05;

    /// A tracker of `reference` with `gains`; `v_min` [m/s] > 0 and `v_max` [m/s] > v_min
    /// (or inf) as above.
    pub fn new(reference: Reference, gains: FlatnessGains, v_min: f64, v_max: f64) -> Result<Self> {
        gains.validate()?;
        positive("v_min", v_min, "m/s")?;
        if v_max.is_nan() || v_max <= v_min {
            return Err(crate::Error::invalid("v_max", v_max, format!("> v_min={v_min:?} [m/s] (inf for no bound)")));
        }
        Ok(FlatnessTracker { reference, gains, v_min, v_max, speed: None })
    }

    /// The virtual input w and the inputs (a, ω) = J⁻¹w at the measured state.
    pub fn law(&self, t: f64, state: &ExtendedState) -> ([f64; 2], [f64; 2]) {
        let s = reference_at(self.reference.as_ref(), t);
        let [x, y, theta, v] = *state;
        let (sin, cos) = theta.sin_cos();
        let g = &self.gains;
        let w1 = s.xdd + g.kpx * (s.x - x) + g.kdx * (s.xd - v * cos);
        let w2 = s.ydd + g.kpy * (s.y - y) + g.kdy * (s.yd - v * sin);
        let v_eff = if v.abs() >= self.v_min { v } else { self.v_min.copysign(if v == 0.0 { 1.0 } else { v }) };
        let a = cos * w1 + sin * w2;
        let omega = (-sin * w1 + cos * w2) / v_eff;
        ([w1, w2], [a, omega])
    }
}

impl Controller for FlatnessTracker {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let (_, [a, omega]) = self.law(t, state);
        let (previous_t, xi) = self.speed.unwrap_or((t, state[3]));
        let xi = (xi + a * (t - previous_t).max(0.0)).clamp(-self.v_max, self.v_max);
        self.speed = Some((t, xi));
        [xi, omega]
    }

    fn reset(&mut self) {
        self.speed = None;
    }
}
