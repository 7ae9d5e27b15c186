//! The navigator's modes and the pure function that picks one each period, why it replans,
//! and why a run fails.

use std::fmt;

use crate::error::Error;

/// The navigator's mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavMode {
    /// Planning (a tick where a plan is made).
    Plan,
    /// Braking to rest to plan again: in motion, no plan from the robot's heading could be made.
    Stop,
    /// Driving straight away from the obstacle its disc touches (a plan cannot start there),
    /// forward or back, to plan again once clear.
    Escape,
    /// Turning in place to the direction of a plan made at rest, before tracking it.
    Turn,
    /// Tracking the plan.
    Track,
    /// Parking at the goal.
    Park,
    /// Parked within tolerance.
    Done,
    /// Stopped: no plan could be made, or time ran out.
    Failed,
}

impl NavMode {
    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            NavMode::Plan => "plan",
            NavMode::Stop => "stop",
            NavMode::Escape => "escape",
            NavMode::Turn => "turn",
            NavMode::Track => "track",
            NavMode::Park => "park",
            NavMode::Done => "done",
            NavMode::Failed => "failed",
        }
    }
}

/// What the period's controller reported, for [`supervise`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Phase {
    /// A plan was made this period.
    pub planned: bool,
    /// Braking to rest before planning again.
    pub stopping: bool,
    /// Driving away from an obstacle the robot touches, before planning again.
    pub escaping: bool,
    /// Turning in place before the plan's reference starts.
    pub turning: bool,
    /// The controller has handed over to the posture regulator.
    pub parking: bool,
    /// Parked within tolerance, and the actuators at rest.
    pub parked_at_rest: bool,
}

/// The mode of a period: done once parked at rest; otherwise plan, escape, stop, turn, park or
/// track.
pub fn supervise(phase: Phase) -> NavMode {
    match phase {
        Phase { parked_at_rest: true, .. } => NavMode::Done,
        Phase { planned: true, .. } => NavMode::Plan,
        Phase { escaping: true, .. } => NavMode::Escape,
        Phase { stopping: true, .. } => NavMode::Stop,
        Phase { turning: true, .. } => NavMode::Turn,
        Phase { parking: true, .. } => NavMode::Park,
        _ => NavMode::Track,
    }
}

/// Why the navigator made a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Replan {
    /// The first plan.
    Start,
    /// The estimate strayed this far from the plan \[m\].
    Strayed(f64),
    /// An obstacle appeared on the rest of the plan.
    ObstacleOnPlan,
    /// The collision monitor braked: the motion commanded would hit an obstacle.
    ObstacleAhead,
}

impl fmt::Display for Replan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Replan::Start => write!(f, "start"),
            Replan::Strayed(distance) => write!(f, "strayed {distance:.2} m from the plan"),
            Replan::ObstacleOnPlan => write!(f, "obstacle on the plan"),
            Replan::ObstacleAhead => write!(f, "obstacle ahead"),
        }
    }
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// No plan could be made at time `t` \[s\].
    Planning {
        /// When \[s\].
        t: f64,
        /// Why.
        error: Error,
    },
    /// The map with a new obstacle could not be inflated.
    Map(Error),
    /// Not parked after `max_time` \[s\].
    OutOfTime(f64),
    /// The tracker returned a non-finite command at time `t` \[s\].
    Controller {
        /// When \[s\].
        t: f64,
        /// The command.
        command: [f64; 2],
    },
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Planning { t, error } => write!(f, "planning at t={t:.2} s failed: {error}"),
            Failure::Map(error) => write!(f, "{error}"),
            Failure::OutOfTime(max_time) => write!(f, "not parked after max_time={max_time:?} s"),
            Failure::Controller { t, command } => {
                write!(f, "the controller returned a non-finite command {command:?} at t={t:.2} s")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every combination: parked at rest wins, then a plan, the escape, the stop, the turn,
    /// parking, tracking.
    #[test]
    fn the_mode_follows_the_phase_in_order_of_precedence() {
        for bits in 0..64u8 {
            let phase = Phase {
                planned: bits & 1 != 0,
                turning: bits & 2 != 0,
                parking: bits & 4 != 0,
                parked_at_rest: bits & 8 != 0,
                stopping: bits & 16 != 0,
                escaping: bits & 32 != 0,
            };
            let expected = if phase.parked_at_rest {
                NavMode::Done
            } else if phase.planned {
                NavMode::Plan
            } else if phase.escaping {
                NavMode::Escape
            } else if phase.stopping {
                NavMode::Stop
            } else if phase.turning {
                NavMode::Turn
            } else if phase.parking {
                NavMode::Park
            } else {
                NavMode::Track
            };
            assert_eq!(supervise(phase), expected, "{phase:?}");
        }
    }

    #[test]
    fn reasons_read_as_before() {
        assert_eq!(Replan::Strayed(0.314).to_string(), "strayed 0.31 m from the plan");
        assert_eq!(Failure::OutOfTime(120.0).to_string(), "not parked after max_time=120.0 s");
    }
}
