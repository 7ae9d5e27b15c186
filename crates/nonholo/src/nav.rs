//! The see-think-act loop on a map: plan (A* on the inflated map), smooth, time-scale
//! (by default time-optimal within [`HEADROOM`] of the bounds, ending at rest; or the
//! lecture's rescaling), track, park; with a noisy
//! state estimate at the control rate, replanning when the robot strays from its plan or an
//! obstacle appears on it. A collision monitor brakes (and replans) when the motion commanded,
//! held for as long as stopping takes, would put the robot's disc on an obstacle: the posture
//! regulator and a tracker off its plan know nothing of the map. A plan made at rest
//! facing away from its path (more than [`TURN_ANGLE`]) starts with a turn in place to the
//! path's direction: a forward plan that starts behind the robot is otherwise tracked in
//! reverse. Parking is the library's [`TrackThenPark`]; the run is done once it is parked and
//! the robot is at rest. The robot's actuators and noise are the simulator's [`Plant`].

use std::sync::Arc;

use crate::control::{
    pose_of_state, reference_at, turn_in_place, AicardiGains, Controller, FlatnessGains, FlatnessTracker,
    KanayamaGains, KanayamaTracker, LqrTracker, LqrWeights, Mode, MpcSettings, MpcTracker, PostureRegulator,
    PurePursuit, PursuitSettings, TrackThenPark,
};
use crate::error::{finite, non_negative, positive, steps, Error, Result};
use crate::geometry::{wrap_angle, Pose};
use crate::model::{unicycle_step_exact, ExtendedState};
use crate::path::{Path, Segment};
use crate::plan::smooth::first_collision;
use crate::plan::{astar, smooth_path, OccupancyGrid, SplinePath};
use crate::robot::{Robot, AT_REST};
use crate::sim::{advance, Noise, Plant};
use crate::timing::{time_optimal, LectureRescaling, OptimalOptions, PhaseProfile, TimingLaw};
use crate::trajectory::{PathTrajectory, Trajectory};

/// The plan uses this fraction of each bound; the rest is the tracker's headroom to correct.
pub const HEADROOM: f64 = 0.9;

/// After a plan, the collision monitor brakes for this long without asking for another \[s\].
const REPLAN_HOLD: f64 = 1.0;

/// A plan made at rest turns the robot in place first when its path leaves more than this
/// far from the robot's heading \[rad\].
pub const TURN_ANGLE: f64 = std::f64::consts::FRAC_PI_4;

/// The path's direction at its start is taken toward the A* path's point this far ahead \[m\].
const LEAD: f64 = 0.5;

/// The turn in place ends within this of the path's direction \[rad\].
const TURN_TOLERANCE: f64 = 0.05;

/// Damping ratio ζ and natural frequency ω_n [rad/s] of the flatness tracker's default gains
/// in a scenario, stiffer than the library's default (ζ = 1, ω_n = 1).
pub const FLATNESS_DAMPING: (f64, f64) = (1.0, 1.5);

/// Which tracker follows the plan, with its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackerSpec {
    /// Flatness-based feedback linearization.
    Flatness(FlatnessGains),
    /// Pure pursuit.
    PurePursuit(PursuitSettings),
    /// Time-varying LQR; the navigator schedules its gains at the control period.
    Lqr(LqrWeights),
    /// Kanayama's law.
    Kanayama(KanayamaGains),
    /// Linear time-varying MPC; its prediction step is its own.
    Mpc(MpcSettings),
}

impl TrackerSpec {
    /// The navigator's flatness gains: ζ and ω_n of [`FLATNESS_DAMPING`].
    pub fn flatness_gains() -> FlatnessGains {
        let (zeta, omega_n) = FLATNESS_DAMPING;
        FlatnessGains::from_damping(zeta, omega_n).expect("the damping constants are valid")
    }

    /// The name a scenario uses for the tracker.
    pub fn name(&self) -> &'static str {
        match self {
            TrackerSpec::Flatness(_) => "flatness",
            TrackerSpec::PurePursuit(_) => "pure_pursuit",
            TrackerSpec::Lqr(_) => "lqr",
            TrackerSpec::Kanayama(_) => "kanayama",
            TrackerSpec::Mpc(_) => "mpc",
        }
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
        let robot = *robot;
        Ok(match *self {
            TrackerSpec::Flatness(gains) => Box::new(FlatnessTracker::new(reference, gains, robot)?),
            TrackerSpec::PurePursuit(settings) => Box::new(PurePursuit::new(reference, settings, robot)?),
            TrackerSpec::Lqr(weights) => Box::new(LqrTracker::new(reference, weights, robot)?),
            TrackerSpec::Kanayama(gains) => Box::new(KanayamaTracker::new(reference, gains, robot)?),
            TrackerSpec::Mpc(settings) => Box::new(MpcTracker::new(reference, settings, robot)?),
        })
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
    /// The robot: the plans' timing bounds (within [`HEADROOM`]), the trackers' and the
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

/// The navigator's mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavMode {
    /// Planning (a tick where a plan is made).
    Plan,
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
            NavMode::Turn => "turn",
            NavMode::Track => "track",
            NavMode::Park => "park",
            NavMode::Done => "done",
            NavMode::Failed => "failed",
        }
    }
}

/// A plan the navigator made.
#[derive(Clone)]
pub struct NavPlan {
    /// When it was made \[s\].
    pub t: f64,
    /// Why: "start", "strayed 0.31 m from the plan", "obstacle on the plan", "obstacle ahead".
    pub reason: String,
    /// The A* path (world points).
    pub grid_path: Vec<[f64; 2]>,
    /// The smooth path.
    pub path: Arc<SplinePath>,
    /// The reference on it, timed by [`NavConfig::timing`].
    pub reference: Arc<PathTrajectory>,
}

/// The direction \[rad\] from `end` toward the first of `points` at least [`LEAD`] from it, or
/// toward the last one when none is that far (a short path).
fn lead_direction(end: [f64; 2], points: impl Iterator<Item = [f64; 2]>) -> Option<f64> {
    let mut toward = None;
    for p in points.filter(|p| p != &end) {
        toward = Some(p);
        if (p[0] - end[0]).hypot(p[1] - end[1]) >= LEAD {
            break;
        }
    }
    toward.map(|p| (p[1] - end[1]).atan2(p[0] - end[0]))
}

/// One control period of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavStep {
    /// Time \[s\].
    pub t: f64,
    /// True state.
    pub state: ExtendedState,
    /// The noisy estimate the navigator acted on.
    pub estimate: ExtendedState,
    /// The navigator's command.
    pub command: [f64; 2],
    /// What the actuators made of it (the robot's limits).
    pub limited: [f64; 2],
    /// The motion input: the limited command plus the input noise.
    pub applied: [f64; 2],
    /// Mode in this period.
    pub mode: NavMode,
}

/// Summary numbers of a run, from the true states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NavMetrics {
    /// Final distance to the goal \[m\].
    pub final_position_error: f64,
    /// Final |wrapped heading error| \[rad\].
    pub final_heading_error: f64,
    /// Length of the driven path \[m\].
    pub driven_length: f64,
    /// Time spent tracking (planning ticks and turns in place included) \[s\].
    pub time_tracking: f64,
    /// Time spent parking \[s\].
    pub time_parking: f64,
}

/// The navigator: call [`Navigator::step`] (or [`Navigator::run_until`]) until it is done.
pub struct Navigator {
    config: NavConfig,
    map: OccupancyGrid,
    inflated: OccupancyGrid,
    /// The map inflated by the radius alone: where the robot's centre puts its disc on an obstacle.
    footprint: OccupancyGrid,
    state: ExtendedState,
    t: f64,
    plant: Plant,
    controller: Option<(TrackThenPark, f64)>,
    /// The heading to turn to in place before the plan's reference starts.
    turn: Option<f64>,
    pending: Option<String>,
    next_obstacle: usize,
    plans: Vec<NavPlan>,
    steps: Vec<NavStep>,
    mode: NavMode,
    failure: Option<String>,
}

impl Navigator {
    /// A navigator on `map` for `config`; the start and goal must be in free space of the
    /// inflated map.
    pub fn new(map: OccupancyGrid, mut config: NavConfig) -> Result<Self> {
        for (name, p) in [("start", config.start), ("goal", config.goal)] {
            finite(&format!("{name}.x"), p.x)?;
            finite(&format!("{name}.y"), p.y)?;
            finite(&format!("{name}.theta"), p.theta)?;
        }
        config.robot.validate()?;
        positive("v_max", config.robot.v_max, "m/s")?;
        non_negative("margin", config.margin, "m")?;
        positive("replan_deviation", config.replan_deviation, "m")?;
        positive("goal_tolerance[0]", config.goal_tolerance[0], "m")?;
        positive("goal_tolerance[1]", config.goal_tolerance[1], "rad")?;
        positive("max_time", config.max_time, "s")?;
        steps("period", config.period, config.max_time)?;
        if config.period > config.max_time {
            return Err(Error::invalid("period", config.period, format!("<= max_time={:?} [s]", config.max_time)));
        }
        let plant = Plant::new(config.robot, config.period, config.noise, 0, config.seed, 0.0)?;
        if let TrackerSpec::Lqr(weights) = &mut config.tracker {
            weights.period = config.period;
        }
        if config.timing == Timing::LectureRescaling {
            positive("omega_max", config.robot.omega_max, "rad/s")?;
        }
        config.tracker.check(&config.robot)?;
        PostureRegulator::new(config.goal, config.park, config.robot)?;
        for (i, o) in config.obstacles.iter().enumerate() {
            non_negative(&format!("obstacles[{i}].t"), o.t, "s")?;
            finite(&format!("obstacles[{i}].x"), o.x)?;
            finite(&format!("obstacles[{i}].y"), o.y)?;
            positive(&format!("obstacles[{i}].radius"), o.radius, "m")?;
        }
        config.obstacles.sort_by(|a, b| a.t.total_cmp(&b.t));
        let [inflated, footprint] = map.inflations([config.robot.radius + config.margin, config.robot.radius])?;
        for (name, p) in [("start", config.start), ("goal", config.goal)] {
            if map.cell_of(p.x, p.y).is_none() {
                return Err(Error::InvalidInput {
                    name: name.into(),
                    value: format!("({:?}, {:?})", p.x, p.y),
                    allowed: "inside the map".into(),
                });
            }
            if !inflated.is_free_at(p.x, p.y) {
                return Err(Error::InvalidInput {
                    name: name.into(),
                    value: format!("({:?}, {:?})", p.x, p.y),
                    allowed: format!(
                        "in free space at least radius + margin = {:?} m from obstacles and the map's edge",
                        config.robot.radius + config.margin
                    ),
                });
            }
        }
        let state = [config.start.x, config.start.y, config.start.theta, 0.0];
        Ok(Navigator {
            plant,
            config,
            map,
            inflated,
            footprint,
            state,
            t: 0.0,
            controller: None,
            turn: None,
            pending: Some("start".into()),
            next_obstacle: 0,
            plans: Vec::new(),
            steps: Vec::new(),
            mode: NavMode::Plan,
            failure: None,
        })
    }

    /// The current mode.
    pub fn mode(&self) -> NavMode {
        self.mode
    }

    /// The time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Why the run failed, if it did.
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }

    /// The plans made so far.
    pub fn plans(&self) -> &[NavPlan] {
        &self.plans
    }

    /// The record so far.
    pub fn steps(&self) -> &[NavStep] {
        &self.steps
    }

    /// Summary numbers of the run so far.
    pub fn metrics(&self) -> NavMetrics {
        let g = self.config.goal;
        let Some(last) = self.steps.last() else { return NavMetrics::default() };
        let time_in = |modes: &[NavMode]| {
            self.steps.iter().filter(|s| modes.contains(&s.mode)).count() as f64 * self.config.period
        };
        let [final_position_error, final_heading_error] = pose_of_state(&last.state).error_to(&g);
        NavMetrics {
            final_position_error,
            final_heading_error,
            driven_length: self
                .steps
                .windows(2)
                .map(|w| (w[1].state[0] - w[0].state[0]).hypot(w[1].state[1] - w[0].state[1]))
                .sum(),
            time_tracking: time_in(&[NavMode::Plan, NavMode::Turn, NavMode::Track]),
            time_parking: time_in(&[NavMode::Park]),
        }
    }

    /// The map as it is now (with the obstacles that appeared).
    pub fn map(&self) -> &OccupancyGrid {
        &self.map
    }

    /// Plans from the estimate; on success the controller is replaced.
    fn plan(&mut self, estimate: &ExtendedState, reason: String) -> Result<()> {
        let start = [estimate[0], estimate[1], estimate[2]];
        let goal = [self.config.goal.x, self.config.goal.y, self.config.goal.theta];
        // Near an obstacle (after a disturbance), plan on the map inflated by the radius only.
        let grid = if self.inflated.is_free_at(start[0], start[1]) { &self.inflated } else { &self.footprint }.clone();
        let grid_path = astar(&grid, [start[0], start[1]], [goal[0], goal[1]])?;
        let cells = || grid_path.cells.iter().map(|&c| grid.centre_of(c));
        let leaving = lead_direction([start[0], start[1]], cells());
        let at_rest = self.plant.previous().iter().all(|c| c.abs() < AT_REST);
        let turn = leaving.filter(|&d| at_rest && wrap_angle(d - start[2]).abs() > TURN_ANGLE);
        let start = [start[0], start[1], turn.unwrap_or(start[2])];
        // Where no spline arrives along the goal heading (a goal facing a wall), arrive along the
        // A* path: parking turns the robot to the goal heading.
        let path =
            match (smooth_path(&grid, &grid_path, start, goal), lead_direction([goal[0], goal[1]], cells().rev())) {
                (Err(Error::Infeasible(_)), Some(back)) => {
                    smooth_path(&grid, &grid_path, start, [goal[0], goal[1], back + std::f64::consts::PI])?
                }
                (path, _) => path?,
            };
        let path = Arc::new(path);
        let robot = self.config.robot;
        let planned = robot.scaled(HEADROOM);
        let law: Arc<dyn TimingLaw> = match self.config.timing {
            Timing::TimeOptimal => {
                let v_start = estimate[3].clamp(0.0, planned.v_max);
                let options = OptimalOptions { slow_start: true, ..Default::default() };
                Arc::new(time_optimal(path.as_ref(), &planned, v_start, 0.0, options)?.law)
            }
            Timing::LectureRescaling => {
                let domain = path.domain();
                let nominal = PhaseProfile::new(vec![domain.0, domain.1], &[planned.v_max; 2])?;
                Arc::new(LectureRescaling::new(
                    path.clone(),
                    Arc::new(nominal),
                    planned.v_max,
                    planned.omega_max,
                    1000,
                )?)
            }
        };
        let reference = Arc::new(PathTrajectory::new(path.clone(), law));
        let tracker = self.config.tracker.build(reference.clone(), &robot)?;
        let park = PostureRegulator::new(self.config.goal, self.config.park, robot)?;
        let switch = TrackThenPark::new(tracker, park, reference.duration(), 0.5, 0.0, self.config.goal_tolerance)?;
        (self.controller, self.turn) = (Some((switch, self.t)), turn);
        let grid_path = cells().collect();
        self.plans.push(NavPlan { t: self.t, reason, grid_path, path, reference });
        Ok(())
    }

    /// Whether the rest of the current plan crosses a blocked cell of the inflated map.
    fn plan_blocked(&self) -> bool {
        let (Some((_, t0)), Some(plan)) = (&self.controller, self.plans.last()) else { return false };
        let u_now = plan.reference.law().at_time(self.t - t0)[0];
        first_collision(&self.inflated, &plan.path, (u_now, plan.path.domain().1)).is_some()
    }

    /// Whether driving `motion` [V, ω] from the pose of `estimate` for one period and then for
    /// as long as braking at a_max takes would put the robot's disc on an obstacle (checked every
    /// half cell along the arc). From a pose already touching one it does not say: the next plan
    /// starts there on the footprint map.
    fn heads_into_obstacle(&self, estimate: &ExtendedState, motion: [f64; 2]) -> bool {
        let pose = [estimate[0], estimate[1], estimate[2]];
        let (speed, a_max) = (motion[0].abs(), self.config.robot.a_max);
        if speed == 0.0 || !self.footprint.is_free_at(pose[0], pose[1]) {
            return false;
        }
        let braking = if a_max.is_finite() { speed * speed / (2.0 * a_max) } else { 0.0 };
        let diagonal = self.map.resolution() * (self.map.width() as f64).hypot(self.map.height() as f64);
        let reach = (speed * self.config.period + braking).min(diagonal);
        let samples = (reach / (0.5 * self.map.resolution())).ceil() as usize;
        (1..=samples).any(|k| {
            let p = unicycle_step_exact(&pose, motion, reach * k as f64 / samples as f64 / speed);
            !self.footprint.is_free_at(p[0], p[1])
        })
    }

    /// One control period.
    pub fn step(&mut self) -> NavMode {
        if matches!(self.mode, NavMode::Done | NavMode::Failed) {
            return self.mode;
        }
        while let Some(o) = self.config.obstacles.get(self.next_obstacle).copied() {
            if o.t > self.t {
                break;
            }
            self.next_obstacle += 1;
            self.map = self.map.with_disc(o.x, o.y, o.radius);
            match self.map.inflations([self.config.robot.radius + self.config.margin, self.config.robot.radius]) {
                Ok([inflated, footprint]) => (self.inflated, self.footprint) = (inflated, footprint),
                Err(e) => return self.fail(e.to_string()),
            }
            if self.plan_blocked() {
                self.pending = Some("obstacle on the plan".into());
            }
        }
        let estimate = self.plant.measure(&self.state);
        let mut mode = NavMode::Track;
        if let Some(reason) = self.pending.take() {
            if let Err(e) = self.plan(&estimate, reason) {
                return self.fail(format!("planning at t={:.2} s failed: {e}", self.t));
            }
            mode = NavMode::Plan;
        }
        let Some((controller, t0)) = self.controller.as_mut() else { return self.fail("no plan".into()) };
        if let Some(heading) = self.turn {
            if wrap_angle(heading - estimate[2]).abs() <= TURN_TOLERANCE {
                (self.turn, *t0) = (None, self.t);
            }
        }
        let local = self.t - *t0;
        let (mut command, parking, parked) = match self.turn {
            Some(heading) => {
                *t0 = self.t; // the reference waits for the turn
                let k2 = self.config.park.k2;
                (self.config.robot.saturate(turn_in_place(k2, heading, estimate[2])), false, false)
            }
            None => (controller.command(local, &estimate), controller.mode() != Mode::Track, controller.parked()),
        };
        if mode != NavMode::Plan {
            mode = match (self.turn, parking) {
                (Some(_), _) => NavMode::Turn,
                (None, true) => NavMode::Park,
                (None, false) => NavMode::Track,
            };
        }
        if mode == NavMode::Track {
            if let Some(plan) = self.plans.last() {
                let r = reference_at(plan.reference.as_ref(), local);
                let off = (estimate[0] - r.x).hypot(estimate[1] - r.y);
                if off > self.config.replan_deviation {
                    self.pending = Some(format!("strayed {off:.2} m from the plan"));
                }
            }
        }
        if self.heads_into_obstacle(&estimate, self.plant.limited(command)) {
            command[0] = 0.0;
            let last_plan = self.plans.last().map_or(f64::NEG_INFINITY, |p| p.t);
            if self.pending.is_none() && self.t - last_plan >= REPLAN_HOLD {
                self.pending = Some("obstacle ahead".into());
            }
        }
        let actuation = self.plant.actuate(command);
        if parked && self.plant.previous().iter().all(|c| c.abs() < AT_REST) {
            mode = NavMode::Done;
        }
        let (limited, applied) = (actuation.limited, actuation.applied);
        self.steps.push(NavStep { t: self.t, state: self.state, estimate, command, limited, applied, mode });
        self.mode = mode;
        if mode == NavMode::Done {
            return mode;
        }
        self.state = advance(&self.state, applied, self.config.period);
        self.t += self.config.period;
        if self.t > self.config.max_time {
            return self.fail(format!("not parked after max_time={:?} s", self.config.max_time));
        }
        self.mode
    }

    fn fail(&mut self, reason: String) -> NavMode {
        self.failure = Some(reason);
        self.mode = NavMode::Failed;
        let state = self.state;
        let zero = [0.0; 2];
        let step = NavStep {
            t: self.t,
            state,
            estimate: state,
            command: zero,
            limited: zero,
            applied: zero,
            mode: NavMode::Failed,
        };
        self.steps.push(step);
        self.mode
    }

    /// Steps until time `t` \[s\] or the end of the run; returns the mode.
    pub fn run_until(&mut self, t: f64) -> NavMode {
        while self.t < t && !matches!(self.mode, NavMode::Done | NavMode::Failed) {
            self.step();
        }
        self.mode
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bad gain is refused when the navigator is made, with the law's own message.
    #[test]
    fn tracker_settings_are_checked_before_the_run() {
        let robot = Robot::default();
        let bad = TrackerSpec::Kanayama(KanayamaGains { kx: -1.0, ..KanayamaGains::default() });
        assert_eq!(bad.check(&robot).unwrap_err().to_string(), "kx=-1.0 must be finite and > 0");
        let unbounded = Robot { omega_max: f64::INFINITY, ..robot };
        let flatness = TrackerSpec::Flatness(FlatnessGains::default());
        assert!(flatness
            .check(&unbounded)
            .unwrap_err()
            .to_string()
            .starts_with("omega_max=inf must be finite [rad/s]"));
        for good in [flatness, TrackerSpec::Mpc(MpcSettings::default()), TrackerSpec::Lqr(LqrWeights::default())] {
            good.check(&robot).unwrap();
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
        let mut tracker = TrackerSpec::Mpc(MpcSettings::default()).build(reference, &robot).unwrap();
        let [v, omega] = tracker.command(1.0, &[-1.0, 0.2, 0.0, 0.3]);
        assert!((v - 0.3).abs() < 1e-6, "V = {v}");
        assert!(omega.abs() <= 0.5 + 1e-6, "ω = {omega}");
    }
}
