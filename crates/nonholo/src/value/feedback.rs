//! Feedback from a value: the optimal control read off ∇V, and a least-restrictive safety
//! filter over any controller.

use std::sync::Arc;

use super::{Meaning, ValueFunction};
use crate::control::{Controller, Mode};
use crate::error::{finite, Error, Result};
use crate::model::ExtendedState;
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

/// The optimal control of a value, u* = argmin_u ∇V·f(x, u) (argmax for an avoid value), from
/// the interpolated gradient: bang-bang in V over the value's speed interval and in ω at
/// ±omega_max. It drives to the target around the obstacles with no reference and no planner
/// from any start inside the value's set, and refuses to start outside it.
pub struct ValueController {
    value: Arc<ValueFunction>,
    robot: Robot,
}

impl ValueController {
    /// The controller of `value` on `robot`, whose bounds must contain the value's dynamics.
    pub fn new(value: Arc<ValueFunction>, robot: Robot) -> Result<Self> {
        check_within(&value, &robot)?;
        Ok(ValueController { value, robot })
    }

    /// The value it follows.
    pub fn value(&self) -> &Arc<ValueFunction> {
        &self.value
    }
}

impl Controller for ValueController {
    /// u* at the measured pose; at rest (0, 0) off the grid.
    fn command(&mut self, _t: f64, state: &ExtendedState) -> [f64; 2] {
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
/// controller's command passes unchanged while the avoid value V(x) > `margin`; at or below
/// it, the command is the one nearest the nominal (in V and ω, each over the value's bound on
/// it) among those with ∇V·f(x, u) ≥ 0, which do not let the value fall, or where there is
/// none, the one that raises it fastest. Its mode is then [`Mode::Safe`]. Off the value's grid
/// it cannot judge, and passes the nominal command.
pub struct SafetyFilter {
    nominal: Box<dyn Controller>,
    value: Arc<ValueFunction>,
    margin: f64,
    stepped_in: bool,
    interventions: usize,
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
        Ok(SafetyFilter { nominal, value, margin, stepped_in: false, interventions: 0 })
    }

    /// The periods in which it replaced the nominal command since the last reset.
    pub fn interventions(&self) -> usize {
        self.interventions
    }

    /// The command nearest `nominal` with ∇V·f ≥ 0 at heading θ for the gradient p.
    fn safe_command(&self, nominal: [f64; 2], theta: f64, p: [f64; 3]) -> [f64; 2] {
        let d = self.value.dynamics();
        let (sin, cos) = libm::sincos(theta);
        let robot = self.nominal.robot();
        // Normalized inputs x = V / v_s, y = ω / ω_max in the box [x_lo, x_hi] × [−1, 1].
        let v_s = d.speed[0].abs().max(d.speed[1].abs()).max(f64::MIN_POSITIVE);
        let (x_lo, x_hi) = (d.speed[0].max(-robot.v_max) / v_s, d.speed[1].min(robot.v_max) / v_s);
        let (a, b) = ((p[0] * cos + p[1] * sin) * v_s, p[2] * d.omega_max);
        let u = [(nominal[0] / v_s).clamp(x_lo, x_hi), (nominal[1] / d.omega_max).clamp(-1.0, 1.0)];
        if a * u[0] + b * u[1] >= 0.0 || (a == 0.0 && b == 0.0) {
            return [u[0] * v_s, u[1] * d.omega_max];
        }
        // On the line a·x + b·y = 0, the points s·(−b, a)/|(a, b)| inside the box.
        let norm = a.hypot(b);
        let dir = [-b / norm, a / norm];
        let (mut s_lo, mut s_hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (k, (lo, hi)) in [(x_lo, x_hi), (-1.0, 1.0)].into_iter().enumerate() {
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
            [s * dir[0] * v_s, s * dir[1] * d.omega_max]
        } else {
            d.optimal_control(1.0, (sin, cos), p)
        }
    }
}

impl Controller for SafetyFilter {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let nominal = self.nominal.command(t, state);
        let value = self.value.at(&state[..3]).unwrap_or(f64::NEG_INFINITY);
        self.stepped_in = false;
        if value > self.margin {
            return nominal;
        }
        let Some(p) = gradient_at(&self.value, state) else { return nominal };
        let safe = self.robot().saturate(self.safe_command(nominal, state[2], p));
        self.stepped_in = safe != nominal;
        self.interventions += usize::from(self.stepped_in);
        safe
    }

    fn reset(&mut self) {
        self.nominal.reset();
        self.stepped_in = false;
        self.interventions = 0;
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
