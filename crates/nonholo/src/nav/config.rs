//! What the navigator is asked to do: the task, the robot, the tracker and the run's settings,
//! typed, with their defaults and checks.

use std::sync::Arc;

use crate::control::{AicardiGains, Controller, PostureRegulator, TrackerKind};
use crate::error::{finite, non_negative, positive, steps, Error, Result};
use crate::geometry::Pose;
use crate::path::{Path, Segment};
use crate::robot::Robot;
use crate::settings::{Value, Values};
use crate::sim::Noise;
use crate::timing::PhaseProfile;
use crate::trajectory::{PathTrajectory, Trajectory};

/// Which tracker follows the plan, with its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerSpec {
    /// The tracker.
    pub kind: &'static TrackerKind,
    /// Its settings; a field set at the run's period ([`crate::settings::Field::run_period`],
    /// the LQR's schedule) takes the navigator's control period.
    pub settings: Values,
}

impl TrackerSpec {
    /// The tracker `kind` at its defaults.
    pub fn of(kind: &'static TrackerKind) -> Self {
        TrackerSpec { kind, settings: kind.defaults() }
    }

    /// Refuses bad settings before the run rather than at its first plan: builds the tracker
    /// once, on a straight metre driven at half the speed bound.
    pub fn check(&self, robot: &Robot) -> Result<()> {
        let path: Arc<dyn Path> = Arc::new(Segment::new(0.0, 0.0, 0.0, 1.0)?);
        let law = PhaseProfile::new(vec![0.0, 1.0], &[0.5 * robot.v_max; 2])?;
        self.build(Arc::new(PathTrajectory::new(path, Arc::new(law))), robot).map(drop)
    }

    /// The tracker of `reference` for `robot`.
    pub fn build(&self, reference: Arc<dyn Trajectory>, robot: &Robot) -> Result<Box<dyn Controller>> {
        self.kind.build(reference, &self.settings, *robot)
    }

    /// The same tracker, its fields set at the run's period given `period` \[s\].
    pub fn at_period(mut self, period: f64) -> Result<Self> {
        for field in self.kind.fields.iter().filter(|field| field.run_period) {
            self.settings.set(field.name, Value::Real(period))?;
        }
        Ok(self)
    }
}

/// How the navigator times its plans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Timing {
    /// The time-optimal law under all four bounds, ending at rest.
    #[default]
    TimeOptimal,
    /// The lecture's rescaling of the constant-speed law u̇ = v_max (the spline's parameter is
    /// its chord length) to |V| ≤ v_max and |ω| ≤ omega_max; accelerations are not bounded, and
    /// the reference ends moving: the posture regulator brings the robot to rest.
    LectureRescaling,
}

impl Timing {
    /// Every timing, in the order scenarios list them.
    pub const ALL: [Timing; 2] = [Timing::TimeOptimal, Timing::LectureRescaling];

    /// The name a scenario uses: `"optimal"` or `"lecture"`.
    pub fn name(&self) -> &'static str {
        match self {
            Timing::TimeOptimal => "optimal",
            Timing::LectureRescaling => "lecture",
        }
    }
}

/// An obstacle (a disc) that appears at time `t` \[s\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// When it appears \[s\].
    pub t: f64,
    /// Centre x \[m\].
    pub x: f64,
    /// Centre y \[m\].
    pub y: f64,
    /// Radius \[m\].
    pub radius: f64,
}

/// A navigation task.
#[derive(Debug, Clone, PartialEq)]
pub struct NavConfig {
    /// Start pose; the robot starts at rest.
    pub start: Pose,
    /// Goal pose.
    pub goal: Pose,
    /// The robot: the plans' timing bounds (within [`super::HEADROOM`]), the trackers' and the
    /// actuators' limits, and its radius; obstacles are inflated by radius + margin.
    pub robot: Robot,
    /// Clearance kept beyond the robot's radius \[m\].
    pub margin: f64,
    /// How plans are timed.
    pub timing: Timing,
    /// The tracker.
    pub tracker: TrackerSpec,
    /// Gains of the posture regulator.
    pub park: AicardiGains,
    /// Control period \[s\].
    pub period: f64,
    /// Noise on the motion and on the state estimate.
    pub noise: Noise,
    /// Seed of the noise.
    pub seed: u64,
    /// Replan when the estimate strays this far from the plan \[m\].
    pub replan_deviation: f64,
    /// Done within (position \[m\], heading \[rad\]) of the goal, at rest.
    pub goal_tolerance: [f64; 2],
    /// Give up after this long \[s\].
    pub max_time: f64,
    /// Obstacles that appear during the run.
    pub obstacles: Vec<Obstacle>,
}

impl NavConfig {
    /// Checks every setting that does not need the map; names the field that is wrong.
    pub fn validate(&self) -> Result<()> {
        for (name, p) in [("start", self.start), ("goal", self.goal)] {
            finite(&format!("{name}.x"), p.x)?;
            finite(&format!("{name}.y"), p.y)?;
            finite(&format!("{name}.theta"), p.theta)?;
        }
        self.robot.validate()?;
        positive("v_max", self.robot.v_max, "m/s")?;
        non_negative("margin", self.margin, "m")?;
        if self.margin > crate::error::LARGEST {
            return Err(Error::invalid("margin", self.margin, format!("<= {:e} [m]", crate::error::LARGEST)));
        }
        positive("replan_deviation", self.replan_deviation, "m")?;
        positive("goal_tolerance[0]", self.goal_tolerance[0], "m")?;
        positive("goal_tolerance[1]", self.goal_tolerance[1], "rad")?;
        positive("max_time", self.max_time, "s")?;
        steps("period", self.period, self.max_time)?;
        if self.period > self.max_time {
            return Err(Error::invalid("period", self.period, format!("<= max_time={:?} [s]", self.max_time)));
        }
        self.noise.validate()?;
        if self.timing == Timing::LectureRescaling {
            positive("omega_max", self.robot.omega_max, "rad/s")?;
        }
        self.tracker.check(&self.robot)?;
        PostureRegulator::new(self.goal, self.park, self.robot)?;
        for (i, o) in self.obstacles.iter().enumerate() {
            non_negative(&format!("obstacles[{i}].t"), o.t, "s")?;
            finite(&format!("obstacles[{i}].x"), o.x)?;
            finite(&format!("obstacles[{i}].y"), o.y)?;
            positive(&format!("obstacles[{i}].radius"), o.radius, "m")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{tracker_kind, TRACKERS};

    /// A bad gain is refused when the navigator is made, with the law's own message.
    #[test]
    fn tracker_settings_are_checked_before_the_run() {
        let robot = Robot::default();
        let kanayama = tracker_kind("kanayama").unwrap();
        let bad = Values::new(kanayama.fields, [("kx".to_string(), Value::Real(-1.0))]);
        assert_eq!(bad.unwrap_err().to_string(), "kx=-1.0 must be finite and > 0");
        let unbounded = Robot { omega_max: f64::INFINITY, ..robot };
        let flatness = TrackerSpec::of(tracker_kind("flatness").unwrap());
        assert!(flatness
            .check(&unbounded)
            .unwrap_err()
            .to_string()
            .starts_with("omega_max=inf must be finite [rad/s]"));
        for kind in &TRACKERS {
            TrackerSpec::of(kind).check(&robot).unwrap();
        }
    }

    /// The navigator's MPC commands within the robot's bounds: far behind a 0.8 m/s reference it
    /// asks for the robot's 0.3 m/s.
    #[test]
    fn the_mpc_tracker_takes_the_robots_bounds() {
        let path: Arc<dyn Path> = Arc::new(Segment::new(0.0, 0.0, 0.0, 10.0).unwrap());
        let law = PhaseProfile::new(vec![0.0, 10.0], &[0.8, 0.8]).unwrap();
        let reference: Arc<dyn Trajectory> = Arc::new(PathTrajectory::new(path, Arc::new(law)));
        let robot = Robot {
            v_max: 0.3,
            omega_max: 0.5,
            a_max: f64::INFINITY,
            omega_dot_max: f64::INFINITY,
            ..Robot::default()
        };
        let mut tracker = TrackerSpec::of(tracker_kind("mpc").unwrap()).build(reference, &robot).unwrap();
        let [v, omega] = tracker.command(1.0, &[-1.0, 0.2, 0.0, 0.3]);
        assert!((v - 0.3).abs() < 1e-6, "V = {v}");
        assert!(omega.abs() <= 0.5 + 1e-6, "ω = {omega}");
    }
}
