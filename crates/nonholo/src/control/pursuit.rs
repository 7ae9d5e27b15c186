//! Geometric tracking by pure pursuit (Coulter 1992, "Implementation of the pure pursuit path
//! tracking algorithm"): steer on the arc through a target point of the reference ahead of the
//! robot, κ = 2 sin α / ℓ, ω = κV; the speed follows the reference with a longitudinal
//! correction, V = V_d + k_v e_x.

use super::{reference_position_and_speed_at, Controller, Reference, TrackerKind};
use crate::error::Result;
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Kind, Search, Settings, Value, Values};
use crate::trajectory::Trajectory;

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
        let end = reference.duration();
        let from = (t + self.settings.lookahead_time).min(end.max(t));
        let frame = RobotFrame::of(state);
        let target = target_in_robot_frame(reference, &frame, from, self.settings.lookahead);
        let (now, speed) = reference_position_and_speed_at(reference, t);
        let v = speed + self.settings.kv * frame.point(now)[0];
        let curvature = arc_curvature(target, self.settings.lookahead);
        [v, curvature * v]
    }
}

/// The frame of the robot at a measured state: x ahead, y to its left.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RobotFrame {
    x: f64,
    y: f64,
    sin: f64,
    cos: f64,
}

impl RobotFrame {
    /// The frame of the robot at `state`.
    pub(crate) fn of(state: &ExtendedState) -> Self {
        let (sin, cos) = libm::sincos(state[2]);
        RobotFrame { x: state[0], y: state[1], sin, cos }
    }

    /// The world point (x, y) \[m\] in this frame.
    pub(crate) fn point(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (x - self.x, y - self.y);
        [self.cos * dx + self.sin * dy, -self.sin * dx + self.cos * dy]
    }
}

/// Pure pursuit's target in the robot's frame: the first point of `reference` at least
/// `lookahead` \[m\] from the robot among its times `from` + k·[`SEARCH_STEP`] \[s\], k = 0, 1, …;
/// past the reference's end, its final position (which may be nearer). The steps gallop
/// (1, 2, 4, … of them) to a point far enough, then bisect back to the first one, as a walk
/// step by step finds it where the distance grows along the reference (a few evaluations
/// instead of one per step).
pub(crate) fn target_in_robot_frame(
    reference: &dyn Trajectory,
    frame: &RobotFrame,
    from: f64,
    lookahead: f64,
) -> [f64; 2] {
    let end = reference.duration();
    let target_at = |k: u64| frame.point(reference.position((from + k as f64 * SEARCH_STEP).clamp(0.0, end)));
    // Squared distances compared (an overflow to inf compares as far, as it is).
    let lookahead2 = lookahead * lookahead;
    let far = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1] >= lookahead2;
    let first = target_at(0);
    if far(first) || from >= end {
        return first;
    }
    // The last step, at or past the end.
    let last = ((end - from) / SEARCH_STEP).ceil().max(1.0) as u64;
    let (mut near, mut ahead) = (0u64, 1u64.min(last));
    let mut target = target_at(ahead);
    while !far(target) && ahead < last {
        near = ahead;
        ahead = (2 * ahead).min(last);
        target = target_at(ahead);
    }
    if !far(target) {
        return target;
    }
    // The first far step in (near, ahead].
    while ahead - near > 1 {
        let middle = near + (ahead - near) / 2;
        let point = target_at(middle);
        if far(point) {
            (ahead, target) = (middle, point);
        } else {
            near = middle;
        }
    }
    target
}

/// The curvature \[1/m\] of the arc from the robot through `target` (in its frame), κ =
/// 2y/ℓ², with ℓ² held at least `lookahead`²: past the reference's end the target may be
/// nearer, and the curvature stays ≤ 2|y|/lookahead².
pub(crate) fn arc_curvature(target: [f64; 2], lookahead: f64) -> f64 {
    let distance2 = (target[0] * target[0] + target[1] * target[1]).max(lookahead * lookahead);
    2.0 * target[1] / distance2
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
