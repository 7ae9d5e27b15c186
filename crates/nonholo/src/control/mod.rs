//! Closed-loop control: one controller protocol, the trackers of a time-parameterized
//! reference, the posture regulator, and the track-then-park switch.
//!
//! A controller maps the time and the measured state `[x, y, θ, V]` to the command `[V, ω]`.
//! Its per-tick call allocates nothing, the MPC's included (tests/no_allocation.rs counts), so
//! a robot's control loop can call it directly. The laws are pure functions of (state,
//! reference, gains). Every controller is built for a
//! [`Robot`] and commands within its bounds on V, ω and the wheel speeds ([`Robot::saturate`]);
//! rate limits, noise and delay belong to the plant.

use std::sync::Arc;

use crate::error::Result;
use crate::geometry::{Frame, Pose};
use crate::model::ExtendedState;
use crate::robot::Robot;
use crate::settings::{Field, Values};
use crate::trajectory::{Sample, Trajectory};

pub mod flatness;
pub mod kanayama;
pub mod lqr;
pub mod mpc;
pub mod posture;
pub mod pursuit;
pub mod regulated_pursuit;
mod stage_qp;
pub mod switch;

pub use flatness::{inverted_speed, FlatnessGains, FlatnessTracker, LOW_SPEED};
pub use kanayama::{KanayamaGains, KanayamaTracker};
pub use lqr::{LqrTracker, LqrWeights};
pub use mpc::{MpcSettings, MpcTracker};
pub use posture::{AicardiGains, PostureRegulator};
pub use pursuit::{PurePursuit, PursuitSettings};
pub use regulated_pursuit::{RegulatedPurePursuit, RegulatedPursuitSettings};
pub use stage_qp::{SolverStatus, SolverTick};
pub use switch::{turn_in_place, Mode, TrackThenPark, HOLD};

/// The controller protocol.
pub trait Controller: Send {
    /// The command `[V [m/s], ω [rad/s]]` at time t \[s\] for the measured state
    /// `[x, y, θ, V]`.
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2];
    /// Forgets any internal state (integrators, previous commands, the switch's mode).
    fn reset(&mut self);
    /// The robot it drives: its commands are within this robot's bounds.
    fn robot(&self) -> &Robot;
    /// Whether it can start from `state`: an error saying why not (a value's controller outside
    /// the value's set); every other controller can.
    fn check_start(&self, _state: &ExtendedState) -> Result<()> {
        Ok(())
    }
    /// Its phase: [`Mode::Track`] for a tracker.
    fn mode(&self) -> Mode {
        Mode::Track
    }
    /// The law as a pure function of (t, state), before the robot's saturation of the command:
    /// (V, ω) for the laws on V and ω; (a, ω) for the flatness tracker, which integrates a into
    /// its speed command and whose law is itself bounded (|a| ≤ a_max, |ω| ≤ omega_max: the
    /// bounded input nearest J⁻¹w); None where the command depends on earlier ones (MPC, the
    /// switch).
    fn law(&self, _t: f64, _state: &ExtendedState) -> Option<[f64; 2]> {
        None
    }
    /// For a tracker whose command depends on its reference only through the reference's
    /// sample at t ([`reference_at`]): that reference. A closed loop that samples it anyway
    /// passes its sample to [`Controller::command_at`]; a batch of robots on one reference
    /// samples it once per period for all of them.
    fn sampled(&self) -> Option<&Reference> {
        None
    }
    /// [`Controller::command`] given `sample`, the sample at t of [`Controller::sampled`]'s
    /// reference; the same command, without sampling the reference again.
    fn command_at(&mut self, t: f64, sample: &Sample, state: &ExtendedState) -> [f64; 2] {
        let _ = sample;
        self.command(t, state)
    }
    /// For a tracker of [`Controller::sampled`]'s reference whose law runs in lanes: that law.
    /// A batch runs the robots that share it, its robot and the reference vectorized
    /// ([`crate::sim::lanes`]), the law's state (the flatness tracker's speed) held in the
    /// lanes from its reset; the controller itself is left as it was.
    fn lane_law(&self) -> Option<LaneLaw> {
        None
    }
    /// What the optimization behind the last command did (MPC: its QP); None for a controller
    /// without one, before its first command, or when its last command did not run it.
    fn solver(&self) -> Option<SolverTick> {
        None
    }
}

/// A law that runs in lanes, with its gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LaneLaw {
    /// Kanayama et al.'s ([`KanayamaTracker`]).
    Kanayama(KanayamaGains),
    /// The flatness tracker's ([`FlatnessTracker`]).
    Flatness(FlatnessGains),
}

/// The gains of a [`LaneLaw`], as the lanes run it: its command before the robot's saturation
/// at a measured state, given the sine and cosine of its heading and the reference's sample.
pub(crate) trait LaneGains: Copy {
    /// The command; `xi` and `dt` \[s\] are the flatness tracker's speed (its last command's,
    /// at first the measured one) and the time since its last command.
    fn unbounded(
        &self,
        robot: &Robot,
        s: &Sample,
        state: &ExtendedState,
        sincos: (f64, f64),
        xi: f64,
        dt: f64,
    ) -> [f64; 2];
}

/// The reference at t; past its end, its final pose at rest (a reference is never held past
/// its end with a non-zero velocity).
pub fn reference_at(reference: &dyn Trajectory, t: f64) -> Sample {
    let end = reference.duration();
    if t <= end {
        return reference.sample(t.max(0.0));
    }
    let s = reference.sample(end);
    Sample { t, x: s.x, y: s.y, theta: s.theta, ..Sample::default() }
}

/// The position \[m\] and speed [m/s] of the reference at t as [`reference_at`] gives them
/// (past its end, its final position at rest), computed without the rest of the sample.
pub fn reference_position_and_speed_at(reference: &dyn Trajectory, t: f64) -> ([f64; 2], f64) {
    let end = reference.duration();
    if t <= end {
        reference.position_and_speed(t.max(0.0))
    } else {
        (reference.position(end), 0.0)
    }
}

/// The pose of the reference at t (as [`reference_at`] gives it), computed alone.
pub fn reference_pose_at(reference: &dyn Trajectory, t: f64) -> Pose {
    reference.pose(t.clamp(0.0, reference.duration()))
}

/// The pose of a reference sample.
pub fn pose_of(s: &Sample) -> Pose {
    Pose::new(s.x, s.y, s.theta)
}

/// The frame of a reference sample: at its pose, its axes turned by θ, which where the
/// reference moves is its direction of motion (ẋ, ẏ)/V, without a sincos.
pub fn frame_of(s: &Sample) -> Frame {
    // Above 1e-150 m/s the quotients are the direction to within 1e-170 of each component.
    if s.v.abs() >= 1e-150 {
        Frame::along(pose_of(s), [s.xd / s.v, s.yd / s.v])
    } else {
        Frame::new(pose_of(s))
    }
}

/// The pose of a measured state.
pub fn pose_of_state(state: &ExtendedState) -> Pose {
    Pose::new(state[0], state[1], state[2])
}

/// A tracker as the scenario, sweep and tune files, the CLI and the Python classes know it:
/// its name, its settings as data ([`Field`]s), and how to build it. Adding a tracker is its
/// law's file and its entry in [`TRACKERS`].
pub struct TrackerKind {
    /// Its name in files and on the command line (`kanayama`).
    pub name: &'static str,
    /// The law and its paper, in one line.
    pub summary: &'static str,
    /// Its settings.
    pub fields: &'static [Field],
    build: fn(Reference, &Values, Robot) -> Result<Box<dyn Controller>>,
}

impl TrackerKind {
    /// The tracker of `reference` for `robot` with `settings` (of this kind's fields).
    pub fn build(&self, reference: Reference, settings: &Values, robot: Robot) -> Result<Box<dyn Controller>> {
        assert!(std::ptr::eq(settings.fields(), self.fields), "the settings of another kind than {}", self.name);
        (self.build)(reference, settings, robot)
    }

    /// The default settings.
    pub fn defaults(&self) -> Values {
        Values::defaults(self.fields)
    }
}

impl std::fmt::Debug for TrackerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TrackerKind({})", self.name)
    }
}

impl PartialEq for TrackerKind {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// Every tracker, in the order the CLI and the tables list them.
pub static TRACKERS: [TrackerKind; 6] =
    [flatness::TRACKER, pursuit::TRACKER, regulated_pursuit::TRACKER, lqr::TRACKER, kanayama::TRACKER, mpc::TRACKER];

/// The tracker named `name`, or an error that lists the names.
pub fn tracker_kind(name: &str) -> Result<&'static TrackerKind> {
    TRACKERS.iter().find(|kind| kind.name == name).ok_or_else(|| {
        let names: Vec<String> = TRACKERS.iter().map(|kind| format!("'{}'", kind.name)).collect();
        crate::Error::InvalidInput {
            name: "kind".into(),
            value: format!("'{name}'"),
            allowed: format!("one of {}", names.join(", ")),
        }
    })
}

/// A reference shared by a tracker.
pub type Reference = Arc<dyn Trajectory>;
