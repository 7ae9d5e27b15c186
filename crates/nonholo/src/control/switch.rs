//! Track, then park: a tracker follows the reference and hands over to the posture regulator
//! near the end of the reference or near the goal; the hand-over is final until reset.

use super::{pose_of_state, Controller, PostureRegulator};
use crate::error::{non_negative, Result};
use crate::model::ExtendedState;

/// The switch's phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The tracker is in charge.
    Track,
    /// The posture regulator is in charge.
    Park,
}

/// The switching controller.
pub struct TrackThenPark {
    tracker: Box<dyn Controller>,
    park: PostureRegulator,
    reference_end: f64,
    handover_time: f64,
    handover_radius: f64,
    mode: Mode,
}

impl TrackThenPark {
    /// Hands over from `tracker` to `park` at t ≥ reference_end − handover_time \[s\] or when
    /// the robot is within handover_radius \[m\] of the goal (0 switches that test off).
    pub fn new(
        tracker: Box<dyn Controller>,
        park: PostureRegulator,
        reference_end: f64,
        handover_time: f64,
        handover_radius: f64,
    ) -> Result<Self> {
        non_negative("handover_time", handover_time, "s")?;
        non_negative("handover_radius", handover_radius, "m")?;
        Ok(TrackThenPark { tracker, park, reference_end, handover_time, handover_radius, mode: Mode::Track })
    }

    /// The current phase.
    pub fn mode(&self) -> Mode {
        self.mode
    }
}

impl Controller for TrackThenPark {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        if self.mode == Mode::Track {
            let goal = self.park.goal();
            let p = pose_of_state(state);
            let near = (p.x - goal.x).hypot(p.y - goal.y) <= self.handover_radius;
            if t >= self.reference_end - self.handover_time || near {
                self.mode = Mode::Park;
            }
        }
        match self.mode {
            Mode::Track => self.tracker.command(t, state),
            Mode::Park => self.park.command(t, state),
        }
    }

    fn reset(&mut self) {
        self.mode = Mode::Track;
        self.tracker.reset();
    }
}
