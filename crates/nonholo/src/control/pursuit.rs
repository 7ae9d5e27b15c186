//! Geometric tracking by pure pursuit (Coulter 1992, "Implementation of the pure pursuit path
//! tracking algorithm"): steer on the arc through a target point of the reference ahead of the
//! robot, κ = 2 sin α / ℓ, ω = κV; the speed follows the reference with a longitudinal
//! correction, V = V_d + k_v e_x.

use super::{gain, pose_of, pose_of_state, reference_at, Controller, Reference};
use crate::error::{non_negative, Result};
use crate::model::ExtendedState;
use crate::robot::Robot;

/// Settings of pure pursuit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PursuitSettings {
    /// Smallest distance \[m\] from the robot to the target point.
    pub lookahead: f64,
    /// The target is at least this far ahead in time of the reference point \[s\].
    pub lookahead_time: f64,
    /// Gain on the longitudinal error [1/s].
    pub kv: f64,
}

impl Default for PursuitSettings {
    fn default() -> Self {
        PursuitSettings { lookahead: 0.1, lookahead_time: 0.1, kv: 2.0 }
    }
}

/// The pure-pursuit tracker.
pub struct PurePursuit {
    reference: Reference,
    settings: PursuitSettings,
    robot: Robot,
}

/// Steps of the forward search for the target point, over the reference's time \[s\].
const SEARCH_STEP: f64 = 0.02;

impl PurePursuit {
    /// A tracker of `reference` for `robot`; lookahead > 0 \[m\], lookahead_time ≥ 0 \[s\],
    /// kv > 0 [1/s].
    pub fn new(reference: Reference, settings: PursuitSettings, robot: Robot) -> Result<Self> {
        gain("lookahead", settings.lookahead)?;
        non_negative("lookahead_time", settings.lookahead_time, "s")?;
        gain("kv", settings.kv)?;
        robot.validate()?;
        Ok(PurePursuit { reference, settings, robot })
    }

    /// The law, unbounded, at the measured state and time t.
    pub fn unbounded(&self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let robot = pose_of_state(state);
        let now = reference_at(self.reference.as_ref(), t);
        let along = pose_of(&now).relative_to(&robot).x;
        let v = now.v + self.settings.kv * along;
        let end = self.reference.duration();
        let mut time = (t + self.settings.lookahead_time).min(end.max(t));
        let mut target = pose_of(&reference_at(self.reference.as_ref(), time)).relative_to(&robot);
        while target.x.hypot(target.y) < self.settings.lookahead && time < end {
            time = (time + SEARCH_STEP).min(end);
            target = pose_of(&reference_at(self.reference.as_ref(), time)).relative_to(&robot);
        }
        // ℓ² ≥ lookahead²: past the reference's end the target is the final pose, which may be
        // closer than the lookahead; the arc's curvature stays ≤ 2|y|/lookahead².
        let distance2 = (target.x * target.x + target.y * target.y).max(self.settings.lookahead.powi(2));
        let curvature = 2.0 * target.y / distance2;
        [v, curvature * v]
    }
}

impl Controller for PurePursuit {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        self.robot.saturate(self.unbounded(t, state))
    }

    fn law(&self, t: f64, state: &ExtendedState) -> Option<[f64; 2]> {
        Some(self.unbounded(t, state))
    }

    fn reset(&mut self) {}

    fn robot(&self) -> &Robot {
        &self.robot
    }
}
