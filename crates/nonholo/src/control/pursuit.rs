//! Geometric tracking by pure pursuit (Coulter 1992, "Implementation of the pure pursuit path
//! tracking algorithm"): steer on the arc through a target point of the reference ahead of the
//! robot, κ = 2 sin α / ℓ, ω = κV; the speed follows the reference with a longitudinal
//! correction, V = V_d + k_v e_x.

use super::{reference_position_and_speed_at, Controller, Reference, TrackerKind};
use crate::error::Result;
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Kind, Search, Settings, Value, Values};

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

impl Settings for PursuitSettings {
    /// Ahead by 0.3 s, not less: the arc's curvature 2y/ℓ² turns on the lateral error y, and
    /// at the navigator's speeds (1.2 m/s) under its noisy test (1 cm of measurement noise) a
    /// target 0.1 s ahead, ℓ ≈ 0.12 m, saturated ω at 1 cm of y, overshot and drove into the
    /// walls in 4 of 10 seeds (docs/robustness.md); farther ahead, it cuts the suite's corners
    /// by more than a centimetre.
    const FIELDS: &'static [Field] = &[
        Field::gain("lookahead", "m", 0.1, "smallest distance from the robot to the target point")
            .searched(&[Search::log(0.05, 1.0)]),
        Field::gain("lookahead_time", "s", 0.3, "the target is at least this far ahead in time of the reference point")
            .of_kind(Kind::NonNegative)
            .searched(&[Search::linear(0.0, 1.0)]),
        Field::gain("kv", "1/s", 2.0, "gain on the longitudinal error").searched(&[Search::log(0.1, 10.0)]),
    ];

    fn from_values(values: &Values) -> Self {
        let [lookahead, lookahead_time, kv] = ["lookahead", "lookahead_time", "kv"].map(|name| values.real(name));
        PursuitSettings { lookahead, lookahead_time, kv }
    }

    fn to_list(&self) -> Vec<Value> {
        [self.lookahead, self.lookahead_time, self.kv].map(Value::Real).to_vec()
    }
}

impl Default for PursuitSettings {
    /// 0.1 m, 0.3 s, 2 /s.
    fn default() -> Self {
        Self::defaults()
    }
}

/// Pure pursuit in [`super::TRACKERS`].
pub const TRACKER: TrackerKind = TrackerKind {
    name: "pure_pursuit",
    summary: "pure pursuit (Coulter 1992) with a longitudinal speed correction",
    fields: PursuitSettings::FIELDS,
    build: |reference, values, robot| {
        Ok(Box::new(PurePursuit::new(reference, PursuitSettings::from_values(values), robot)?))
    },
};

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
        settings.values()?;
        robot.validate()?;
        Ok(PurePursuit { reference, settings, robot })
    }

    /// The law, unbounded, at the measured state and time t.
    pub fn unbounded(&self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let reference = self.reference.as_ref();
        // A point of the reference in the robot's frame (the target needs only its position).
        let (sin, cos) = libm::sincos(state[2]);
        let in_robot_frame = |x: f64, y: f64| {
            let (dx, dy) = (x - state[0], y - state[1]);
            [cos * dx + sin * dy, -sin * dx + cos * dy]
        };
        let end = reference.duration();
        let target_at = |time: f64| {
            let [x, y] = reference.position(time.clamp(0.0, end));
            in_robot_frame(x, y)
        };
        let mut time = (t + self.settings.lookahead_time).min(end.max(t));
        let mut target = target_at(time);
        // Squared distances compared (an overflow to inf compares as far, as it is).
        let lookahead2 = self.settings.lookahead * self.settings.lookahead;
        while target[0] * target[0] + target[1] * target[1] < lookahead2 && time < end {
            time = (time + SEARCH_STEP).min(end);
            target = target_at(time);
        }
        let (now, speed) = reference_position_and_speed_at(reference, t);
        let v = speed + self.settings.kv * in_robot_frame(now[0], now[1])[0];
        // ℓ² ≥ lookahead²: past the reference's end the target is the final pose, which may be
        // closer than the lookahead; the arc's curvature stays ≤ 2|y|/lookahead².
        let distance2 = (target[0] * target[0] + target[1] * target[1]).max(lookahead2);
        let curvature = 2.0 * target[1] / distance2;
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
