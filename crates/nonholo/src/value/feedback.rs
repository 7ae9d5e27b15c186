//! Feedback from a value: the optimal control read off ∇V, and a least-restrictive safety
//! filter over any controller.

use std::sync::Arc;

use super::{Meaning, ValueFunction};
use crate::control::{Controller, Mode};
use crate::error::{finite, Error, Result};
use crate::model::{unicycle_step_exact, ExtendedState};
use crate::robot::Robot;

/// The gradient of `value` at the pose of `state` (x, y, θ); None off the grid or where it is
/// not finite.
fn gradient_at(value: &ValueFunction, state: &ExtendedState) -> Option<[f64; 3]> {
    let mut p = [0.0; 3];
    value.gradient(&state[..3], &mut p).ok()?;
    p.iter().all(|g| g.is_finite()).then_some(p)
}

/// The value's dynamics must be within the robot's bounds: its commands are then the robot's.
fn check_within(value: &ValueFunction, robot: &Robot) -> Result<()> {
    robot.validate()?;
    let d = value.dynamics();
    let v = d.speed[0].abs().max(d.speed[1].abs());
    if v > robot.v_max * (1.0 + 1e-12) {
        return Err(Error::invalid("value.speed", v, format!("<= the robot's v_max={:?} [m/s]", robot.v_max)));
    }
    if d.omega_max > robot.omega_max * (1.0 + 1e-12) {
        return Err(Error::invalid(
            "value.omega_max",
            d.omega_max,
            format!("<= the robot's omega_max={:?} [rad/s]", robot.omega_max),
        ));
    }
    Ok(())
}

/// The optimal control of a value, u* = argmin_u ∇V·f(x, u) (argmax for an avoid value),
/// taken as dynamic programming takes it: among the controls at the corners of the input box
/// ([`Unicycle::extreme_controls`](super::Unicycle::extreme_controls)), the one whose exact
/// motion over the time to cross a cell at top speed ends at the least (greatest) interpolated
/// value. To first order that is the argmin of ∇V·f; unlike the gradient, it does not fail
/// where the value jumps or borders +∞ (an obstacle). Where no candidate ends on the grid with
/// a finite value it falls back to the gradient's control. It drives to the target around the
/// obstacles with no reference and no planner from any start inside the value's set, and
/// refuses to start outside it. The value's car
/// turns and changes speed at once: on a robot whose `omega_dot_max` or `a_max` makes it lag
/// the bang-bang commands, a path that grazes an obstacle or the set's edge may leave the set.
pub struct ValueController {
    value: Arc<ValueFunction>,
    robot: Robot,
    controls: Vec<[f64; 2]>,
    /// How far ahead a control is judged \[s\].
    lookahead: f64,
}

impl ValueController {
    /// The controller of `value` on `robot`, whose bounds must contain the value's dynamics.
    pub fn new(value: Arc<ValueFunction>, robot: Robot) -> Result<Self> {
        check_within(&value, &robot)?;
        let d = value.dynamics();
        let top = d.speed[0].abs().max(d.speed[1].abs());
        let cell = value.grid().spacing(0).max(value.grid().spacing(1));
        // A robot that can only turn in place judges over the time to turn by a cell.
        let lookahead = if top > 0.0 { cell / top } else { value.grid().spacing(2) / d.omega_max };
        Ok(ValueController { controls: d.extreme_controls(), lookahead, value, robot })
    }

    /// The value it follows.
    pub fn value(&self) -> &Arc<ValueFunction> {
        &self.value
    }
}

impl Controller for ValueController {
    /// u* at the measured pose; at rest (0, 0) off the grid.
    fn command(&mut self, _t: f64, state: &ExtendedState) -> [f64; 2] {
        // Down the value for a reach or minimum-time value, up for an avoid value.
        let sign = self.value.meaning().objective().sign();
        let pose = [state[0], state[1], state[2]];
        let mut best: Option<([f64; 2], f64)> = None;
        for &u in &self.controls {
            let end = unicycle_step_exact(&pose, u, self.lookahead);
            if !self.value.grid().holds(&end) {
                continue;
            }
            let score = -sign * self.value.at(&end).unwrap_or(f64::INFINITY);
            if score.is_finite() && best.is_none_or(|(_, s)| score < s) {
                best = Some((u, score));
            }
        }
        if let Some((u, _)) = best {
            return self.robot.saturate(u);
        }
        match gradient_at(&self.value, state) {
            Some(p) => {
                let sign = self.value.meaning().objective().sign();
                let u = self.value.dynamics().optimal_control(sign, libm::sincos(state[2]), p);
                self.robot.saturate(u)
            }
            None => [0.0, 0.0],
        }
    }

    fn reset(&mut self) {}

    fn robot(&self) -> &Robot {
        &self.robot
    }

    /// A start must be on the grid and inside the value's set: V ≤ 0 for a reach value, V > 0
    /// for an avoid value, a finite time for a minimum-time value.
    fn check_start(&self, state: &ExtendedState) -> Result<()> {
        self.value.grid().check_inside("initial", &state[..3])?;
        let v = self.value.at(&state[..3])?;
        if self.value.meaning().inside(v) {
            return Ok(());
        }
        Err(Error::Infeasible(format!(
            "the start ({:.3}, {:.3}, {:.3}) is outside the {} value's set: V = {v:.4}",
            state[0],
            state[1],
            state[2],
            self.value.meaning().name()
        )))
    }
}

/// A least-restrictive safety filter (Fisac et al., "A general safety framework for
/// learning-based control in uncertain robotic systems", IEEE TAC 64(7), 2019): the nominal
/// controller's command passes unchanged while the avoid value V(x) > `margin` + the braking
/// distance at the measured speed, V²/(2 a_max) (the value's unit is the obstacles' distance,
/// metres; the value itself knows no acceleration bound); at or below
/// it, the command is the one nearest the nominal (in V and ω, each over the value's bound on
/// it), among those the actuators can reach within a period, with ∇V·f(x, u) ≥ 0, which do
/// not let the value fall, or where there is none, the reachable one that raises it fastest. Its mode is then [`Mode::Safe`]. Off the value's grid
/// it cannot judge, and passes the nominal command.
pub struct SafetyFilter {
    nominal: Box<dyn Controller>,
    value: Arc<ValueFunction>,
    margin: f64,
    stepped_in: bool,
    interventions: usize,
    /// When the last command was issued, and what the actuators made of it.
    taken: Option<(f64, [f64; 2])>,
}

impl SafetyFilter {
    /// The filter of `nominal` by the avoid value `value`, stepping in at V ≤ `margin`.
    pub fn new(nominal: Box<dyn Controller>, value: Arc<ValueFunction>, margin: f64) -> Result<Self> {
        if value.meaning() != Meaning::Avoid {
            return Err(Error::InvalidInput {
                name: "value".into(),
                value: value.meaning().name().into(),
                allowed: "an avoid value (positive where safe)".into(),
            });
        }
        finite("margin", margin)?;
        check_within(&value, nominal.robot())?;
        Ok(SafetyFilter { nominal, value, margin, stepped_in: false, interventions: 0, taken: None })
    }

    /// The periods in which it replaced the nominal command since the last reset.
    pub fn interventions(&self) -> usize {
        self.interventions
    }

    /// `nominal` where the value at `state` is above the margin and the braking distance at the
    /// measured speed, V²/(2 a_max) (the value is kinematic: it knows no bound on the
    /// acceleration), or off the grid; else [`SafetyFilter::safe_command`].
    fn filtered(&self, t: f64, state: &ExtendedState, nominal: [f64; 2]) -> [f64; 2] {
        let value = self.value.at(&state[..3]).unwrap_or(f64::NEG_INFINITY);
        let braking = state[3] * state[3] / (2.0 * self.robot().a_max);
        match gradient_at(&self.value, state) {
            Some(p) if value <= self.margin + braking => {
                self.robot().saturate(self.safe_command(t, nominal, state[2], p))
            }
            _ => nominal,
        }
    }

    /// The commands the actuators can reach at `t` \[s\]: within the value's and the robot's
    /// bounds, and within a_max and omega_dot_max of the last command the actuators took
    /// ([`Robot::limit`], as the plant applies it) over the time since; (V range, ω range).
    fn reachable(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let d = self.value.dynamics();
        let robot = self.nominal.robot();
        let speed = [d.speed[0].max(-robot.v_max), d.speed[1].min(robot.v_max)];
        let turn = [-d.omega_max, d.omega_max];
        let Some((since, last)) = self.taken.filter(|(since, _)| t > *since) else { return (speed, turn) };
        let dt = t - since;
        let within = |bounds: [f64; 2], centre: f64, rate: f64| {
            let range = [bounds[0].max(centre - rate * dt), bounds[1].min(centre + rate * dt)];
            if range[0] <= range[1] {
                range
            } else {
                bounds
            }
        };
        (within(speed, last[0], robot.a_max), within(turn, last[1], robot.omega_dot_max))
    }

    /// The command nearest `nominal` with ∇V·f ≥ 0 at heading θ for the gradient p, among those
    /// the actuators can reach ([`SafetyFilter::reachable`]); where none has it, the reachable
    /// one with the largest ∇V·f.
    fn safe_command(&self, t: f64, nominal: [f64; 2], theta: f64, p: [f64; 3]) -> [f64; 2] {
        let d = self.value.dynamics();
        let (sin, cos) = libm::sincos(theta);
        // Normalized inputs x = V / v_s, y = ω / ω_max in the box of the reachable commands.
        let v_s = d.speed[0].abs().max(d.speed[1].abs()).max(f64::MIN_POSITIVE);
        let (speed, turn) = self.reachable(t);
        let bounds = [[speed[0] / v_s, speed[1] / v_s], [turn[0] / d.omega_max, turn[1] / d.omega_max]];
        let (a, b) = ((p[0] * cos + p[1] * sin) * v_s, p[2] * d.omega_max);
        let u = [
            (nominal[0] / v_s).clamp(bounds[0][0], bounds[0][1]),
            (nominal[1] / d.omega_max).clamp(bounds[1][0], bounds[1][1]),
        ];
        let command = |x: f64, y: f64| [x * v_s, y * d.omega_max];
        if a * u[0] + b * u[1] >= 0.0 || (a == 0.0 && b == 0.0) {
            return command(u[0], u[1]);
        }
        // On the line a·x + b·y = 0, the points s·(−b, a)/|(a, b)| inside the box.
        let norm = a.hypot(b);
        let dir = [-b / norm, a / norm];
        let (mut s_lo, mut s_hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (k, [lo, hi]) in bounds.into_iter().enumerate() {
            if dir[k].abs() < 1e-15 {
                if !(lo..=hi).contains(&0.0) {
                    s_lo = f64::INFINITY;
                }
                continue;
            }
            let (s1, s2) = (lo / dir[k], hi / dir[k]);
            s_lo = s_lo.max(s1.min(s2));
            s_hi = s_hi.min(s1.max(s2));
        }
        if s_lo <= s_hi {
            let s = (u[0] * dir[0] + u[1] * dir[1]).clamp(s_lo, s_hi);
            command(s * dir[0], s * dir[1])
        } else {
            let corner = |k: usize, slope: f64| if slope > 0.0 { bounds[k][1] } else { bounds[k][0] };
            command(corner(0, a), corner(1, b))
        }
    }
}

impl Controller for SafetyFilter {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let nominal = self.nominal.command(t, state);
        let command = self.filtered(t, state, nominal);
        self.stepped_in = command != nominal;
        self.interventions += usize::from(self.stepped_in);
        // What the actuators take of it: the plant's limit, from the last one (at first, the
        // measured speed, not turning).
        let (since, last) = self.taken.unwrap_or((t, [state[3], 0.0]));
        self.taken = Some((t, self.robot().limit(command, last, t - since)));
        command
    }

    fn reset(&mut self) {
        self.nominal.reset();
        self.stepped_in = false;
        self.interventions = 0;
        self.taken = None;
    }

    fn robot(&self) -> &Robot {
        self.nominal.robot()
    }

    fn check_start(&self, state: &ExtendedState) -> Result<()> {
        self.nominal.check_start(state)
    }

    fn mode(&self) -> Mode {
        if self.stepped_in {
            Mode::Safe
        } else {
            self.nominal.mode()
        }
    }
}
