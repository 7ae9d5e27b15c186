//! Track, then park: the one parking behaviour of the library and the navigator.
//!
//! A tracker follows the reference and hands over to the Aicardi posture regulator near the
//! end of the reference or near the goal, for good (until reset). Close to the goal the polar
//! angles of a noisy estimate are dominated by its noise (and α is undefined at ρ = 0, where
//! the law commands nothing), so once the estimate is within [`HOLD`] of the position
//! tolerance the robot stops translating and turns in place to the goal heading; it
//! translates again only when the estimate leaves the tolerance (a hysteresis, so that noise
//! does not flip it between the two).

use super::{pose_of_state, Controller, PostureRegulator, SolverTick};
use crate::error::{non_negative, positive, Error, Result};
use crate::geometry::wrap_angle;
use crate::model::ExtendedState;
use crate::robot::Robot;

/// Parking stops translating once the estimate is within this fraction of the position
/// tolerance, and translates again only when it leaves the tolerance.
pub const HOLD: f64 = 0.6;

/// A controller's phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Tracking the reference.
    Track,
    /// The posture regulator drives to the goal.
    Park,
    /// At the goal position: turning in place to the goal heading.
    Align,
    /// A safety filter replaced the nominal command.
    Safe,
}

impl Mode {
    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Track => "track",
            Mode::Park => "park",
            Mode::Align => "align",
            Mode::Safe => "safe",
        }
    }
}

/// The turn in place to `heading` from the heading `theta` \[rad\]: V = 0, ω = k·(heading error),
/// with the gain k [1/s].
pub fn turn_in_place(k: f64, heading: f64, theta: f64) -> [f64; 2] {
    [0.0, k * wrap_angle(heading - theta)]
}

/// The switching controller.
pub struct TrackThenPark {
    tracker: Box<dyn Controller>,
    park: PostureRegulator,
    reference_end: f64,
    handover_time: f64,
    handover_radius: f64,
    tolerance: [f64; 2],
    mode: Mode,
    heading_error: f64,
}

impl TrackThenPark {
    /// Hands over from `tracker` to `park` (for the same robot) at t ≥ reference_end −
    /// handover_time \[s\] or when the robot is within handover_radius \[m\] of the goal (0
    /// switches that test off); parked within `tolerance` (position \[m\], heading \[rad\]).
    pub fn new(
        tracker: Box<dyn Controller>,
        park: PostureRegulator,
        reference_end: f64,
        handover_time: f64,
        handover_radius: f64,
        tolerance: [f64; 2],
    ) -> Result<Self> {
        non_negative("handover_time", handover_time, "s")?;
        non_negative("handover_radius", handover_radius, "m")?;
        positive("tolerance[0]", tolerance[0], "m")?;
        positive("tolerance[1]", tolerance[1], "rad")?;
        if park.robot() != tracker.robot() {
            return Err(Error::InvalidInput {
                name: "park".into(),
                value: format!("a regulator for {:?}", park.robot()),
                allowed: format!("for the tracker's robot {:?}", tracker.robot()),
            });
        }
        Ok(TrackThenPark {
            tracker,
            park,
            reference_end,
            handover_time,
            handover_radius,
            tolerance,
            mode: Mode::Track,
            heading_error: f64::INFINITY,
        })
    }

    /// Whether the robot is parked: turning in place at the goal, its estimated heading within
    /// half the heading tolerance (the caller checks that it is at rest).
    pub fn parked(&self) -> bool {
        self.mode == Mode::Align && self.heading_error <= 0.5 * self.tolerance[1]
    }
}

impl Controller for TrackThenPark {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let goal = self.park.goal();
        let [distance, heading_error] = pose_of_state(state).error_to(&goal);
        self.heading_error = heading_error;
        if self.mode == Mode::Track
            && (t >= self.reference_end - self.handover_time || distance <= self.handover_radius)
        {
            self.mode = Mode::Park;
        }
        if self.mode != Mode::Track {
            let tolerance = if self.mode == Mode::Align { self.tolerance[0] } else { HOLD * self.tolerance[0] };
            self.mode = if distance <= tolerance { Mode::Align } else { Mode::Park };
        }
        match self.mode {
            Mode::Track | Mode::Safe => self.tracker.command(t, state),
            Mode::Park => self.park.command(t, state),
            Mode::Align => self.robot().saturate(turn_in_place(self.park.gains().k2, goal.theta, state[2])),
        }
    }

    fn reset(&mut self) {
        self.mode = Mode::Track;
        self.heading_error = f64::INFINITY;
        self.tracker.reset();
    }

    fn robot(&self) -> &Robot {
        self.tracker.robot()
    }

    fn mode(&self) -> Mode {
        self.mode
    }

    /// The tracker's, in the periods it commands (its last tick is stale once parking).
    fn solver(&self) -> Option<SolverTick> {
        self.tracker.solver().filter(|_| self.mode == Mode::Track)
    }
}
