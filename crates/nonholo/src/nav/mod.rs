//! The see-think-act loop on a map: plan (A* on the inflated map), smooth, time-scale
//! (by default time-optimal within [`HEADROOM`] of the bounds, ending at rest; or the
//! lecture's rescaling), track, park; with a noisy
//! state estimate at the control rate, replanning when the robot strays from its plan or an
//! obstacle appears on it. A collision monitor brakes (and replans) when the motion commanded,
//! held for as long as stopping takes, would put the robot's disc on an obstacle: the posture
//! regulator and a tracker off its plan know nothing of the map. A plan made at rest
//! facing away from its path (more than [`TURN_ANGLE`]) starts with a turn in place to the
//! path's direction: a forward plan that starts behind the robot is otherwise tracked in
//! reverse. Where the estimate puts the robot's centre on the footprint map (its disc on an
//! obstacle), no plan starts: the robot escapes, driving straight (forward or back, whichever
//! leads away from the nearest blocked cell) until its centre is clear, and plans again at
//! rest. Parking is the library's [`TrackThenPark`]; the run is done once it is parked and the
//! robot is at rest. The robot's actuators and noise are the simulator's [`Plant`].
//!
//! In parts: what it is asked ([`config`]: the task, robot, tracker and settings), where its
//! grid paths come from ([`Planner`], A* by default, its search grids kept until the map
//! changes), and which mode each period is in ([`supervise`], a pure function), with why it
//! replans ([`Replan`]) and why a run fails ([`Failure`]).

pub mod config;
mod planner;
mod supervisor;

use std::sync::Arc;

pub use config::{NavConfig, Obstacle, Timing, TrackerSpec};
pub use planner::{AstarPlanner, Layer, Planner};
pub use supervisor::{supervise, Failure, NavMode, Phase, Replan};

use crate::control::{
    pose_of_state, reference_pose_at, turn_in_place, Controller, Mode, PostureRegulator, SolverTick, TrackThenPark,
};
use crate::error::{Error, Result};
use crate::geometry::{wrap_angle, Pose};
use crate::model::{unicycle_step_exact, ExtendedState};
use crate::path::Path;
use crate::path::SplinePath;
use crate::plan::smooth::first_collision;
use crate::plan::{smooth_path, OccupancyGrid};
use crate::robot::AT_REST;
use crate::sim::{advance, Plant};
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

/// An escape from an obstacle drives at this fraction of v_max.
const ESCAPE_SPEED: f64 = 0.25;

/// Driving straight away from the obstacle the robot's disc touches, where no plan can start.
struct Escape {
    /// +1 forward, −1 back: the way along the heading that leads away from the nearest blocked
    /// cell.
    direction: f64,
    /// Where it started \[m\].
    from: [f64; 2],
    /// Why no plan could start there.
    error: Error,
}

/// A plan the navigator made.
#[derive(Clone)]
pub struct NavPlan {
    /// When it was made \[s\].
    pub t: f64,
    /// Why it was made.
    pub reason: Replan,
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
    toward.map(|p| libm::atan2(p[1] - end[1], p[0] - end[0]))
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
    /// The reference pose at this period while tracking (None while planning, turning or parking).
    pub reference: Option<Pose>,
    /// Whether a limit of the robot changed the command this period.
    pub saturated: bool,
    /// What the tracker's optimization did this period (MPC: its QP's status and iterations);
    /// None without one.
    pub solver: Option<SolverTick>,
}

impl NavStep {
    /// Whether the tracker's optimization failed this period (an MPC tick stopped by its
    /// budget or infeasible: see [`crate::control::mpc`]).
    pub fn solver_failed(&self) -> bool {
        SolverTick::failed(self.solver)
    }

    /// The distance \[m\] and |heading difference| \[rad\] of the true state to the reference
    /// tracked this period (None where none is).
    pub fn tracking_errors(&self) -> Option<[f64; 2]> {
        self.reference.map(|r| pose_of_state(&self.state).error_to(&r))
    }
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
    /// RMS distance of the true position to the reference while tracking \[m\] (0 without tracking).
    pub rms_tracking_error: f64,
    /// Largest distance of the true position to the reference while tracking \[m\].
    pub max_tracking_error: f64,
    /// ∫ (V² + ω²) dt of the applied input \[m²/s, rad²/s\].
    pub control_effort: f64,
    /// Fraction of periods where a limit of the robot changed the command.
    pub saturated_fraction: f64,
    /// Periods whose tracker optimization failed (MPC).
    pub solver_failures: usize,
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
    planner: Box<dyn Planner>,
    controller: Option<(TrackThenPark, f64)>,
    /// The heading to turn to in place before the plan's reference starts.
    turn: Option<f64>,
    pending: Option<Replan>,
    /// Braking to rest before the pending plan (in motion, none could be made).
    stopping: bool,
    /// Driving away from an obstacle before the pending plan (none can start where it is).
    escape: Option<Escape>,
    next_obstacle: usize,
    plans: Vec<NavPlan>,
    steps: Vec<NavStep>,
    mode: NavMode,
    failure: Option<Failure>,
}

impl Navigator {
    /// A navigator on `map` for `config`, planning by A*; the start and goal must be in free
    /// space of the inflated map.
    pub fn new(map: OccupancyGrid, config: NavConfig) -> Result<Self> {
        Navigator::with_planner(map, config, Box::new(AstarPlanner::default()))
    }

    /// [`Navigator::new`] with another planner.
    pub fn with_planner(map: OccupancyGrid, mut config: NavConfig, planner: Box<dyn Planner>) -> Result<Self> {
        config.validate()?;
        let plant = Plant::new(config.robot, config.period, config.noise, 0, config.seed, 0.0)?;
        config.tracker = config.tracker.at_period(config.period)?;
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
            planner,
            config,
            map,
            inflated,
            footprint,
            state,
            t: 0.0,
            controller: None,
            turn: None,
            pending: Some(Replan::Start),
            stopping: false,
            escape: None,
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
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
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
        let tracking: Vec<f64> = self.steps.iter().filter_map(|s| s.tracking_errors().map(|[e, _]| e)).collect();
        let period = self.config.period;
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
            rms_tracking_error: if tracking.is_empty() {
                0.0
            } else {
                (tracking.iter().map(|e| e * e).sum::<f64>() / tracking.len() as f64).sqrt()
            },
            max_tracking_error: tracking.iter().copied().fold(0.0, f64::max),
            control_effort: self.steps.iter().map(|s| (s.applied[0].powi(2) + s.applied[1].powi(2)) * period).sum(),
            saturated_fraction: self.steps.iter().filter(|s| s.saturated).count() as f64 / self.steps.len() as f64,
            solver_failures: self.steps.iter().filter(|s| s.solver_failed()).count(),
        }
    }

    /// The map as it is now (with the obstacles that appeared).
    pub fn map(&self) -> &OccupancyGrid {
        &self.map
    }

    /// Plans from the estimate; on success the controller is replaced.
    fn plan(&mut self, estimate: &ExtendedState, reason: Replan) -> Result<()> {
        let start = [estimate[0], estimate[1], estimate[2]];
        let goal = [self.config.goal.x, self.config.goal.y, self.config.goal.theta];
        // Near an obstacle (after a disturbance), plan on the map inflated by the radius only.
        let (layer, grid) = if self.inflated.is_free_at(start[0], start[1]) {
            (Layer::Inflated, &self.inflated)
        } else {
            (Layer::Footprint, &self.footprint)
        };
        let grid_path = self.planner.plan(layer, grid, [start[0], start[1]], [goal[0], goal[1]])?;
        let cells = || grid_path.cells.iter().map(|&c| grid.centre_of(c));
        let leaving = lead_direction([start[0], start[1]], cells());
        let at_rest = self.plant.previous().iter().all(|c| c.abs() < AT_REST);
        let turn = leaving.filter(|&d| at_rest && wrap_angle(d - start[2]).abs() > TURN_ANGLE);
        let start = [start[0], start[1], turn.unwrap_or(start[2])];
        // Where no spline arrives along the goal heading (a goal facing a wall), arrive along the
        // A* path: parking turns the robot to the goal heading.
        let path = match (smooth_path(grid, &grid_path, start, goal), lead_direction([goal[0], goal[1]], cells().rev()))
        {
            (Err(Error::Infeasible(_)), Some(back)) => {
                smooth_path(grid, &grid_path, start, [goal[0], goal[1], back + std::f64::consts::PI])?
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
                    planned.drive,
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

    /// A start within the goal's position tolerance needs no path: the posture regulator parks
    /// the robot from where it stands (it turns in place to the goal heading).
    fn park_where_it_stands(&mut self) -> Result<()> {
        let park = PostureRegulator::new(self.config.goal, self.config.park, self.config.robot)?;
        let switch = TrackThenPark::new(Box::new(park.clone()), park, 0.0, 0.0, 0.0, self.config.goal_tolerance)?;
        (self.controller, self.turn) = (Some((switch, self.t)), None);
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
    /// half cell along the arc): its centre on the footprint map's blocked cells, or the disc on
    /// a blocked cell's square, deeper than it is now (a robot that touches may drive out). From
    /// a centre already on the footprint map's blocked cells it does not say: the robot escapes.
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
        // The gap between the disc and the nearest blocked square (< 0: they overlap): a motion
        // that would overlap, deeper than the robot does now, is braked.
        let radius = self.config.robot.radius;
        let gap = |p: [f64; 3]| self.map.clearance(p[0], p[1], radius + self.map.resolution()) - radius;
        let now = gap(pose);
        (1..=samples).any(|k| {
            let p = unicycle_step_exact(&pose, motion, reach * k as f64 / samples as f64 / speed);
            let g = gap(p);
            !self.footprint.is_free_at(p[0], p[1]) || (g < 0.0 && g < now)
        })
    }

    /// +1 or −1: the way along the estimate's heading that leads away from the nearest blocked
    /// square of the map within the robot's radius and margin (back where none is, or where it
    /// lies square to the heading).
    fn away_from_obstacle(&self, estimate: &ExtendedState) -> f64 {
        let reach = self.config.robot.radius + self.config.margin + self.map.resolution();
        let (sin, cos) = libm::sincos(estimate[2]);
        match self.map.nearest_blocked(estimate[0], estimate[1], reach) {
            Some(([x, y], _)) if cos * (estimate[0] - x) + sin * (estimate[1] - y) > 0.0 => 1.0,
            _ => -1.0,
        }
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
            self.map.add_disc(o.x, o.y, o.radius);
            // Each layer updated around the disc alone: the cost of an obstacle is its cells'.
            let (radius, margin) = (self.config.robot.radius, self.config.margin);
            let updated = self
                .inflated
                .add_inflated_disc(o.x, o.y, o.radius, radius + margin)
                .and_then(|()| self.footprint.add_inflated_disc(o.x, o.y, o.radius, radius));
            if let Err(e) = updated {
                return self.fail(Failure::Map(e));
            }
            self.planner.invalidate();
            if self.plan_blocked() {
                self.pending = Some(Replan::ObstacleOnPlan);
            }
        }
        let estimate = self.plant.measure(&self.state);
        let mut phase = Phase::default();
        let at_rest = self.plant.previous().iter().all(|c| c.abs() < AT_REST);
        if let Some(escape) = &self.escape {
            // Clear of the obstacle: brake, and plan at rest. Farther than the robot's radius
            // from where it started and still touching: there is no way out straight.
            if self.footprint.is_free_at(estimate[0], estimate[1]) {
                (self.escape, self.stopping) = (None, true);
            } else if (estimate[0] - escape.from[0]).hypot(estimate[1] - escape.from[1]) > self.config.robot.radius {
                let error = escape.error.clone();
                return self.fail(Failure::Planning { t: self.t, error });
            }
        }
        // A plan that waits for the robot to stop is made once it is at rest.
        if let Some(reason) = self.pending.take_if(|_| self.escape.is_none() && (at_rest || !self.stopping)) {
            let [distance, _] = pose_of_state(&estimate).error_to(&self.config.goal);
            let made = if reason == Replan::Start && distance <= self.config.goal_tolerance[0] {
                self.park_where_it_stands()
            } else {
                self.plan(&estimate, reason)
            };
            match made {
                Ok(()) => (phase.planned, self.stopping) = (true, false),
                // In motion no path from the robot's heading may clear the obstacles: stop, and
                // plan again at rest, where the plan may turn the robot in place first.
                Err(Error::Infeasible(_)) if !at_rest && self.controller.is_some() => {
                    (self.pending, self.stopping) = (Some(reason), true);
                }
                // The estimate puts the robot's disc on an obstacle (noise, a tracker that cut a
                // corner), where no plan starts: drive away from it, then plan again.
                Err(error) if self.controller.is_some() && !self.footprint.is_free_at(estimate[0], estimate[1]) => {
                    let direction = self.away_from_obstacle(&estimate);
                    self.escape = Some(Escape { direction, from: [estimate[0], estimate[1]], error });
                    self.pending = Some(reason);
                }
                Err(error) => return self.fail(Failure::Planning { t: self.t, error }),
            }
        }
        (phase.stopping, phase.escaping) = (self.stopping, self.escape.is_some());
        let Some((controller, t0)) = self.controller.as_mut() else {
            unreachable!("the first period plans, and a failed plan ends the run")
        };
        if let Some(heading) = self.turn {
            if wrap_angle(heading - estimate[2]).abs() <= TURN_TOLERANCE {
                (self.turn, *t0) = (None, self.t);
            }
        }
        let local = self.t - *t0;
        phase.turning = self.turn.is_some();
        let (mut command, parked, solver) = match (self.turn, &self.escape) {
            (_, Some(escape)) => ([escape.direction * ESCAPE_SPEED * self.config.robot.v_max, 0.0], false, None),
            // The actuators brake to rest at the robot's a_max and omega_dot_max.
            _ if self.stopping => ([0.0; 2], false, None),
            (Some(heading), None) => {
                *t0 = self.t; // the reference waits for the turn
                let k2 = self.config.park.k2;
                (self.config.robot.saturate(turn_in_place(k2, heading, estimate[2])), false, None)
            }
            (None, None) => {
                let command = controller.command(local, &estimate);
                phase.parking = controller.mode() != Mode::Track;
                (command, controller.parked(), controller.solver())
            }
        };
        if !command.iter().all(|c| c.is_finite()) {
            return self.fail(Failure::Controller { t: self.t, command });
        }
        let reference = match (supervise(phase), self.plans.last()) {
            (NavMode::Track, Some(plan)) => Some(reference_pose_at(plan.reference.as_ref(), local)),
            _ => None,
        };
        if let Some(r) = reference {
            let off = (estimate[0] - r.x).hypot(estimate[1] - r.y);
            if off > self.config.replan_deviation {
                self.pending = Some(Replan::Strayed(off));
            }
        }
        if self.heads_into_obstacle(&estimate, self.plant.limited(command)) {
            command[0] = 0.0;
            let last_plan = self.plans.last().map_or(f64::NEG_INFINITY, |p| p.t);
            if self.pending.is_none() && self.t - last_plan >= REPLAN_HOLD {
                self.pending = Some(Replan::ObstacleAhead);
            }
        }
        let actuation = self.plant.actuate(command);
        phase.parked_at_rest = parked && self.plant.previous().iter().all(|c| c.abs() < AT_REST);
        let mode = supervise(phase);
        let (limited, applied, saturated) = (actuation.limited, actuation.applied, actuation.saturated);
        let reference = reference.filter(|_| mode == NavMode::Track);
        let step = NavStep {
            t: self.t,
            state: self.state,
            estimate,
            command,
            limited,
            applied,
            mode,
            reference,
            saturated,
            solver,
        };
        self.steps.push(step);
        self.mode = mode;
        if mode == NavMode::Done {
            return mode;
        }
        // The run ends at max_time: a period that would pass it (beyond rounding) is not driven.
        if self.t + self.config.period > self.config.max_time + 1e-9 * self.config.period {
            return self.fail(Failure::OutOfTime(self.config.max_time));
        }
        self.state = advance(&self.state, applied, self.config.period);
        self.t += self.config.period;
        self.mode
    }

    fn fail(&mut self, failure: Failure) -> NavMode {
        self.failure = Some(failure);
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
            reference: None,
            saturated: false,
            solver: None,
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
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::control::AicardiGains;
    use crate::geometry::Pose;
    use crate::plan::{GridPath, Occupancy};
    use crate::sim::Noise;
    use crate::Robot;

    /// An 8 m × 4 m floor without obstacles, in cells of 10 cm.
    fn open_floor() -> OccupancyGrid {
        OccupancyGrid::new(80, 40, 0.1, Pose::default(), vec![Occupancy::Free; 80 * 40]).unwrap()
    }

    /// From (1, 2) to (7, 2) on [`open_floor`], the flatness tracker, no noise, the `obstacles`.
    fn across_open_floor(obstacles: Vec<Obstacle>) -> NavConfig {
        NavConfig {
            start: Pose::new(1.0, 2.0, 0.0),
            goal: Pose::new(7.0, 2.0, 0.0),
            robot: Robot::default(),
            margin: 0.05,
            timing: Timing::TimeOptimal,
            tracker: TrackerSpec::of(crate::control::tracker_kind("flatness").unwrap()),
            park: AicardiGains::default(),
            period: 0.02,
            noise: Noise::default(),
            seed: 0,
            replan_deviation: 0.3,
            goal_tolerance: [0.05, 0.05],
            max_time: 60.0,
            obstacles,
        }
    }

    /// A* behind a planner that counts what the navigator asks of it.
    struct Counting {
        inner: AstarPlanner,
        plans: Arc<AtomicUsize>,
        invalidations: Arc<AtomicUsize>,
    }

    impl Planner for Counting {
        fn plan(&mut self, layer: Layer, grid: &OccupancyGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath> {
            self.plans.fetch_add(1, Ordering::Relaxed);
            self.inner.plan(layer, grid, start, goal)
        }

        fn invalidate(&mut self) {
            self.invalidations.fetch_add(1, Ordering::Relaxed);
            self.inner.invalidate();
        }
    }

    /// The navigator plans through the planner it is given, once per plan it records, and tells
    /// it when the map changes; the run parks with it.
    #[test]
    fn a_planner_of_ones_own_stands_in_for_a_star() {
        let config = across_open_floor(vec![Obstacle { t: 2.0, x: 4.5, y: 2.0, radius: 0.3 }]);
        let (plans, invalidations) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
        let planner =
            Counting { inner: AstarPlanner::default(), plans: plans.clone(), invalidations: invalidations.clone() };
        let mut navigator = Navigator::with_planner(open_floor(), config, Box::new(planner)).unwrap();
        assert_eq!(navigator.run_until(60.0), NavMode::Done, "{:?}", navigator.failure());
        assert_eq!(plans.load(Ordering::Relaxed), navigator.plans().len());
        assert_eq!(invalidations.load(Ordering::Relaxed), 1);
        assert_eq!(navigator.plans()[0].reason, Replan::Start);
        assert!(navigator.plans().len() >= 2, "the obstacle lies on the first plan");
        assert_eq!(navigator.plans()[1].reason, Replan::ObstacleOnPlan);
    }

    /// An obstacle that appears on the robot's disc (its centre within the radius of it) leaves
    /// no plan that can start there: the robot drives straight away from it (at a quarter of
    /// v_max, no turn), brakes once its centre is clear, plans at rest and parks.
    #[test]
    fn a_robot_that_an_obstacle_touches_escapes_it_and_plans_again() {
        let mut free = Navigator::new(open_floor(), across_open_floor(Vec::new())).unwrap();
        free.run_until(3.0);
        let [x, y, theta, _] = free.state;
        // A disc ahead and to the left of the robot, 3 cm into its own.
        let (radius, obstacle) = (Robot::default().radius, 0.2);
        let gap = radius + obstacle - 0.03;
        let (ox, oy) = (x + gap * (theta + 0.5).cos(), y + gap * (theta + 0.5).sin());
        let obstacles = vec![Obstacle { t: 3.0, x: ox, y: oy, radius: obstacle }];
        let mut navigator = Navigator::new(open_floor(), across_open_floor(obstacles)).unwrap();
        assert_eq!(navigator.run_until(60.0), NavMode::Done, "{:?}", navigator.failure());
        let steps = navigator.steps();
        let escaping: Vec<&NavStep> = steps.iter().filter(|s| s.mode == NavMode::Escape).collect();
        assert!(!escaping.is_empty(), "the robot escapes");
        let v_escape = -ESCAPE_SPEED * Robot::default().v_max;
        assert!(escaping.iter().all(|s| s.command == [v_escape, 0.0]), "straight back, away from the disc ahead");
        let distance = |s: &NavStep| (s.state[0] - ox).hypot(s.state[1] - oy);
        assert!(distance(escaping[escaping.len() - 1]) > distance(escaping[0]));
        let after = steps.iter().position(|s| s.t > escaping[escaping.len() - 1].t).unwrap();
        assert!(navigator.footprint.is_free_at(steps[after].estimate[0], steps[after].estimate[1]));
        let plan = after + steps[after..].iter().position(|s| s.mode == NavMode::Plan).unwrap();
        assert!(steps[plan - 1].limited.iter().all(|c| c.abs() < AT_REST), "planned at rest");
        assert_eq!(navigator.plans().last().map(|p| p.reason), Some(Replan::ObstacleOnPlan));
        // Heading away from the nearest blocked cell, the way out is forward; with none near, back.
        let ahead = [ox - gap * (theta + 0.5).cos(), oy - gap * (theta + 0.5).sin(), theta, 0.0];
        assert_eq!(navigator.away_from_obstacle(&[ahead[0], ahead[1], theta + std::f64::consts::PI, 0.0]), 1.0);
        assert_eq!(navigator.away_from_obstacle(&ahead), -1.0);
        assert_eq!(navigator.away_from_obstacle(&[6.0, 3.0, 0.0, 0.0]), -1.0);
    }
}
