//! Posture regulation in polar coordinates: Aicardi, Casalino, Bicchi and Balestrino (1995),
//! "Closed loop steering of unicycle-like vehicles via Lyapunov techniques", IEEE Robotics &
//! Automation Magazine.
//!
//! In the goal frame (a translation to the goal, then a rotation by −θ_goal) with
//! ρ = √(x² + y²), α = atan2(y, x) − θ + π, δ = α + θ (both wrapped to [-π, π)):
//! V = k1 ρ cos α, ω = k2 α + k1 (sin α cos α / α)(α + k3 δ). Along the closed loop the
//! Lyapunov function L = ½ρ² + ½(α² + k3 δ²) decreases: L̇ = −k1 ρ² cos²α − k2 α² ≤ 0.

use super::{pose_of_state, Controller, Mode};
use crate::elementary::sinc;
use crate::error::Result;
use crate::geometry::{norm, wrap_angle, Frame, Pose};
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Search, Settings, Value, Values};

/// Gains of the Aicardi law, each > 0: k1 [1/s] (speed), k2 [1/s] (turn on α), k3 [—]
/// (weight of δ, the approach direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AicardiGains {
    /// Speed gain k1 [1/s].
    pub k1: f64,
    /// Turn gain k2 [1/s].
    pub k2: f64,
    /// Approach-direction weight k3.
    pub k3: f64,
}

impl Settings for AicardiGains {
    const FIELDS: &'static [Field] = &[
        Field::gain("k1", "1/s", 0.8, "Aicardi et al.'s speed gain on rho").searched(&[Search::log(0.1, 3.0)]),
        Field::gain("k2", "1/s", 1.5, "Aicardi et al.'s turn gain on alpha").searched(&[Search::log(0.3, 8.0)]),
        Field::gain("k3", "", 1.0, "Aicardi et al.'s weight of delta, the approach direction")
            .searched(&[Search::log(0.1, 5.0)]),
    ];

    fn from_values(values: &Values) -> Self {
        let [k1, k2, k3] = ["k1", "k2", "k3"].map(|name| values.real(name));
        AicardiGains { k1, k2, k3 }
    }

    fn to_list(&self) -> Vec<Value> {
        [self.k1, self.k2, self.k3].map(Value::Real).to_vec()
    }
}

impl Default for AicardiGains {
    fn default() -> Self {
        Self::defaults()
    }
}

/// The polar coordinates (ρ \[m\], α \[rad\], δ \[rad\]) of a pose with respect to `goal`.
pub fn polar(state: &ExtendedState, goal: &Frame) -> [f64; 3] {
    let p = goal.express(&pose_of_state(state));
    let rho = norm(p.x, p.y);
    let alpha = wrap_angle(libm::atan2(p.y, p.x) - p.theta + std::f64::consts::PI);
    [rho, alpha, wrap_angle(alpha + p.theta)]
}

/// The Aicardi posture regulator to a goal pose.
#[derive(Debug, Clone)]
pub struct PostureRegulator {
    goal: Frame,
    gains: AicardiGains,
    robot: Robot,
}

impl PostureRegulator {
    /// A regulator to `goal` with gains k1, k2, k3 > 0, for `robot`.
    pub fn new(goal: Pose, gains: AicardiGains, robot: Robot) -> Result<Self> {
        crate::error::coordinate("goal.x", goal.x)?;
        crate::error::coordinate("goal.y", goal.y)?;
        crate::error::finite("goal.theta", goal.theta)?;
        gains.values()?;
        robot.validate()?;
        Ok(PostureRegulator { goal: Frame::new(goal), gains, robot })
    }

    /// The gains.
    pub fn gains(&self) -> AicardiGains {
        self.gains
    }

    /// The goal pose.
    pub fn goal(&self) -> Pose {
        self.goal.origin()
    }

    /// The Lyapunov function L = ½ρ² + ½(α² + k3 δ²) at a state.
    pub fn lyapunov(&self, state: &ExtendedState) -> f64 {
        let [rho, alpha, delta] = polar(state, &self.goal);
        0.5 * rho * rho + 0.5 * (alpha * alpha + self.gains.k3 * delta * delta)
    }

    /// The law at a state: [V, ω]; zero at the goal position, where α is undefined: ρ = 0, or
    /// ρ so small against the coordinates' rounding that α is not known to 1e-3 rad
    /// (ρ ≤ 2¹⁰·ε·(|x| + |y| + |x_goal| + |y_goal|)).
    pub fn unbounded(&self, state: &ExtendedState) -> [f64; 2] {
        let [rho, alpha, delta] = polar(state, &self.goal);
        let goal = self.goal.origin();
        let scale = state[0].abs() + state[1].abs() + goal.x.abs() + goal.y.abs();
        if rho <= 1024.0 * f64::EPSILON * scale || rho == 0.0 {
            return [0.0, 0.0];
        }
        let AicardiGains { k1, k2, k3 } = self.gains;
        let (sin, cos) = libm::sincos(alpha);
        [k1 * rho * cos, k2 * alpha + k1 * sinc(alpha, || sin) * cos * (alpha + k3 * delta)]
    }
}

impl Controller for PostureRegulator {
    /// The law saturated by the robot, both inputs by one factor: the closed loop in (ρ, α, δ)
    /// is linear in (V, ω), so L̇ is scaled by that factor and still ≤ 0.
    fn command(&mut self, _t: f64, state: &ExtendedState) -> [f64; 2] {
        self.robot.saturate(self.unbounded(state))
    }

    fn law(&self, _t: f64, state: &ExtendedState) -> Option<[f64; 2]> {
        Some(self.unbounded(state))
    }

    fn reset(&mut self) {}

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn mode(&self) -> Mode {
        Mode::Park
    }
}
