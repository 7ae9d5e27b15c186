//! The bounds of a time scaling as constraints that compose (the form of TOPP-RA's constraint
//! objects): each yields, over an interval of the path where the path's rates lie in given
//! enclosures, a velocity cap on x = u̇² or an acceleration row |α·ü + β·x| ≤ bound. The solver
//! knows nothing else of a bound, so a new one is one type.

use crate::interval::Interval;
use crate::model::DiffDrive;
use crate::path::RateBounds;
use crate::robot::Robot;

/// An acceleration-type bound |α(u)·ü + β(u)·x(u)| ≤ `bound` at every u of an interval, with
/// α(u) in `alpha` and β(u) in `beta` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Enclosure of the coefficient of ü.
    pub alpha: Interval,
    /// Enclosure of the coefficient of x.
    pub beta: Interval,
    /// The bound (> 0, finite).
    pub bound: f64,
}

/// A bound of the time scaling.
pub trait Constraint: Send + Sync {
    /// The bound's parameter name, e.g. `"v_max"`, reported where it is active.
    fn name(&self) -> &'static str;

    /// The largest x = u̇² allowed anywhere on an interval whose rates lie in `rates`
    /// (`f64::INFINITY`: no cap).
    fn cap(&self, _rates: &RateBounds) -> f64 {
        f64::INFINITY
    }

    /// The acceleration row over an interval whose rates lie in `rates`, if this is an
    /// acceleration-type bound.
    fn row(&self, _rates: &RateBounds) -> Option<Row> {
        None
    }
}

/// x ≤ (bound / max|rate|)², no cap where the rate is 0.
fn cap_of(bound: f64, rate: f64) -> f64 {
    if rate == 0.0 {
        f64::INFINITY
    } else {
        (bound / rate).powi(2)
    }
}

/// |V| = |ds/du|·u̇ ≤ v_max \[m/s\].
pub struct SpeedBound(pub f64);

impl Constraint for SpeedBound {
    fn name(&self) -> &'static str {
        "v_max"
    }
    fn cap(&self, r: &RateBounds) -> f64 {
        cap_of(self.0, r.ds_du.magnitude())
    }
}

/// |ω| = |dθ/du|·u̇ ≤ omega_max [rad/s].
pub struct TurnRateBound(pub f64);

impl Constraint for TurnRateBound {
    fn name(&self) -> &'static str {
        "omega_max"
    }
    fn cap(&self, r: &RateBounds) -> f64 {
        cap_of(self.0, r.dtheta_du.magnitude())
    }
}

/// Each wheel of a differential drive within its speed limit: |σ ± bθ′/2|·u̇ ≤ r·w_max.
pub struct WheelSpeedBound(pub DiffDrive);

impl Constraint for WheelSpeedBound {
    fn name(&self) -> &'static str {
        "wheel_speed_max"
    }
    fn cap(&self, r: &RateBounds) -> f64 {
        let d = &self.0;
        let rim = r.ds_du.magnitude() + 0.5 * d.track_width() * r.dtheta_du.magnitude();
        cap_of(d.wheel_speed_max() * d.wheel_radius(), rim)
    }
}

/// |a| = |σ·ü + σ′·x| ≤ a_max [m/s²].
pub struct AccelerationBound(pub f64);

impl Constraint for AccelerationBound {
    fn name(&self) -> &'static str {
        "a_max"
    }
    fn row(&self, r: &RateBounds) -> Option<Row> {
        Some(Row { alpha: r.ds_du, beta: r.d2s_du2, bound: self.0 })
    }
}

/// |ω̇| = |θ′·ü + θ″·x| ≤ omega_dot_max [rad/s²].
pub struct TurnAccelerationBound(pub f64);

impl Constraint for TurnAccelerationBound {
    fn name(&self) -> &'static str {
        "omega_dot_max"
    }
    fn row(&self, r: &RateBounds) -> Option<Row> {
        Some(Row { alpha: r.dtheta_du, beta: r.d2theta_du2, bound: self.0 })
    }
}

/// The robot's bounds as constraints: V, ω, the drive's wheels, a and ω̇ (the finite ones).
pub fn robot_constraints(robot: &Robot) -> Vec<Box<dyn Constraint>> {
    let mut constraints: Vec<Box<dyn Constraint>> = vec![Box::new(SpeedBound(robot.v_max))];
    if robot.omega_max.is_finite() {
        constraints.push(Box::new(TurnRateBound(robot.omega_max)));
    }
    if let Some(drive) = robot.drive {
        constraints.push(Box::new(WheelSpeedBound(drive)));
    }
    if robot.a_max.is_finite() {
        constraints.push(Box::new(AccelerationBound(robot.a_max)));
    }
    if robot.omega_dot_max.is_finite() {
        constraints.push(Box::new(TurnAccelerationBound(robot.omega_dot_max)));
    }
    constraints
}
