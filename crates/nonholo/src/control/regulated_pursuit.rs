//! Regulated pure pursuit (Macenski, Singh, Martín, Ginés, "Regulated pure pursuit for robot
//! path tracking", Autonomous Robots 47, 2023; Nav2's RPP controller) on a time-indexed
//! reference:
//!
//! - the lookahead scales with the measured speed, ℓ = clamp(|V|·`lookahead_time`,
//!   `min_lookahead`, `max_lookahead`), and the target is the first point of the reference
//!   from the present time on at least ℓ away;
//! - the speed follows the reference and catches up with it, V = V_d + k_v e_x (plain pursuit
//!   trails a time-indexed reference), and is regulated by the curvature: on an arc of radius
//!   R below `min_radius` and below the reference's own radius R_d there (a timed reference
//!   already slows for its own curves), it is scaled by R / min(`min_radius`, R_d), not below
//!   `min_speed`;
//! - where the target lies more than `rotate_angle` off the heading (behind the robot, where
//!   the arc would be a loop), it turns in place toward it first, at omega_max but no faster
//!   than it can stop at the target's bearing α: |ω| ≤ √(2 omega_dot_max |α|).
//!
//! Nav2's regulation by the distance to obstacles needs a costmap, which a tracker has not.

use super::pursuit::{arc_curvature, target_in_robot_frame, RobotFrame};
use super::{reference_at, Controller, Reference, TrackerKind};
use crate::error::{Error, Result};
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Kind, Search, Settings, Value, Values};

/// Settings of regulated pure pursuit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegulatedPursuitSettings {
    /// The lookahead per unit of measured speed \[s\].
    pub lookahead_time: f64,
    /// The shortest lookahead \[m\].
    pub min_lookahead: f64,
    /// The longest lookahead \[m\].
    pub max_lookahead: f64,
    /// Below this radius of the arc the speed is scaled down \[m\].
    pub min_radius: f64,
    /// The curvature's regulation does not slow the robot below this \[m/s\].
    pub min_speed: f64,
    /// It turns in place while the target lies more than this off the heading \[rad\].
    pub rotate_angle: f64,
    /// Gain on the longitudinal error [1/s].
    pub kv: f64,
}

impl Settings for RegulatedPursuitSettings {
    /// Nav2's defaults where they carry over (0.25 m/s, 45°); the lookahead (0.3 s within
    /// 0.1–0.3 m, where Nav2's is 1.5 s within 0.3–0.9 m) and the radius (0.3 m, Nav2's 0.9 m)
    /// shorter for a reference that is tracked in time: the arc's corner error grows as ℓ²κ/2,
    /// and at 0.9 m the regulation slows the robot behind the lecture's reference by 4.8 cm.
    /// At 0.9 m it is more robust: 93 % of the robustness matrix's runs converge, 71 % at
    /// 0.3 m (`nonholo compare --robust`).
    const FIELDS: &'static [Field] = &[
        Field::gain("lookahead_time", "s", 0.3, "the lookahead per unit of measured speed")
            .searched(&[Search::log(0.05, 2.0)]),
        // Searched apart, so that a tuner's draw always has min_lookahead <= max_lookahead.
        Field::gain("min_lookahead", "m", 0.1, "the shortest lookahead").searched(&[Search::log(0.02, 0.2)]),
        Field::gain("max_lookahead", "m", 0.3, "the longest lookahead").searched(&[Search::log(0.2, 1.5)]),
        Field::gain("min_radius", "m", 0.3, "below this radius of the arc the speed is scaled down")
            .searched(&[Search::log(0.1, 3.0)]),
        Field::gain("min_speed", "m/s", 0.25, "the curvature's regulation does not slow the robot below this")
            .of_kind(Kind::NonNegative)
            .searched(&[Search::linear(0.0, 0.5)]),
        Field::gain(
            "rotate_angle",
            "rad",
            0.785,
            "it turns in place while the target lies more than this off the heading",
        )
        .searched(&[Search::linear(0.3, 2.5)]),
        Field::gain("kv", "1/s", 2.0, "gain on the longitudinal error").searched(&[Search::log(0.1, 10.0)]),
    ];

    fn from_values(values: &Values) -> Self {
        let [lookahead_time, min_lookahead, max_lookahead, min_radius, min_speed, rotate_angle, kv] =
            ["lookahead_time", "min_lookahead", "max_lookahead", "min_radius", "min_speed", "rotate_angle", "kv"]
                .map(|name| values.real(name));
        RegulatedPursuitSettings {
            lookahead_time,
            min_lookahead,
            max_lookahead,
            min_radius,
            min_speed,
            rotate_angle,
            kv,
        }
    }

    fn to_list(&self) -> Vec<Value> {
        [
            self.lookahead_time,
            self.min_lookahead,
            self.max_lookahead,
            self.min_radius,
            self.min_speed,
            self.rotate_angle,
            self.kv,
        ]
        .map(Value::Real)
        .to_vec()
    }
}

impl Default for RegulatedPursuitSettings {
    /// 0.3 s within 0.1–0.3 m, 0.3 m, 0.25 m/s, 0.785 rad, 2 /s.
    fn default() -> Self {
        Self::defaults()
    }
}

/// Regulated pure pursuit in [`super::TRACKERS`].
pub const TRACKER: TrackerKind = TrackerKind {
    name: "regulated_pure_pursuit",
    summary:
        "regulated pure pursuit (Macenski et al. 2023): speed-scaled lookahead, curvature regulation, turn in place",
    fields: RegulatedPursuitSettings::FIELDS,
    build: |reference, values, robot| {
        Ok(Box::new(RegulatedPurePursuit::new(reference, RegulatedPursuitSettings::from_values(values), robot)?))
    },
};

/// The regulated pure-pursuit tracker.
pub struct RegulatedPurePursuit {
    reference: Reference,
    settings: RegulatedPursuitSettings,
    robot: Robot,
}

impl RegulatedPurePursuit {
    /// A tracker of `reference` for `robot`; every setting > 0 (min_speed ≥ 0), and
    /// min_lookahead ≤ max_lookahead.
    pub fn new(reference: Reference, settings: RegulatedPursuitSettings, robot: Robot) -> Result<Self> {
        settings.values()?;
        robot.validate()?;
        if settings.max_lookahead < settings.min_lookahead {
            return Err(Error::invalid(
                "max_lookahead",
                settings.max_lookahead,
                format!(">= min_lookahead={:?} [m]", settings.min_lookahead),
            ));
        }
        Ok(RegulatedPurePursuit { reference, settings, robot })
    }

    /// The law, unbounded, at the measured state and time t.
    pub fn unbounded(&self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let s = &self.settings;
        let reference = self.reference.as_ref();
        let lookahead = (state[3].abs() * s.lookahead_time).clamp(s.min_lookahead, s.max_lookahead);
        let frame = RobotFrame::of(state);
        let target = target_in_robot_frame(reference, &frame, t.clamp(0.0, reference.duration()), lookahead);
        let bearing = target[1].atan2(target[0]);
        if bearing.abs() > s.rotate_angle {
            let braking = (2.0 * self.robot.omega_dot_max * bearing.abs()).sqrt();
            return [0.0, self.robot.omega_max.min(braking).copysign(bearing)];
        }
        let now = reference_at(reference, t);
        let v = now.v + s.kv * frame.point([now.x, now.y])[0];
        let curvature = arc_curvature(target, lookahead);
        let radius = 1.0 / curvature.abs();
        // The reference's own radius, V_d/|ω_d| (infinite on a straight or at rest).
        let own = now.v.abs() / now.omega.abs();
        let tightest = s.min_radius.min(if own.is_nan() { f64::INFINITY } else { own });
        let v = if radius < tightest { (v * radius / tightest).max(v.min(s.min_speed)) } else { v };
        [v, curvature * v]
    }
}

impl Controller for RegulatedPurePursuit {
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
