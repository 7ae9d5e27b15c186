//! A lateral-acceleration bound, V²|κ| ≤ a_lat: comfort, payload or tyre grip. It is a
//! velocity cap, |σ·θ′|·x ≤ a_lat, and adding it took this file alone.

use super::constraint::Constraint;
use crate::error::{positive_or_inf, Result};
use crate::path::RateBounds;

/// |V·ω| = V²|κ| ≤ a_lat_max [m/s²].
pub struct LateralAccelerationBound(f64);

impl LateralAccelerationBound {
    /// The bound `a_lat_max` [m/s²] > 0 (inf: none).
    pub fn new(a_lat_max: f64) -> Result<Self> {
        Ok(LateralAccelerationBound(positive_or_inf("a_lat_max", a_lat_max, "m/s^2")?))
    }
}

impl Constraint for LateralAccelerationBound {
    fn name(&self) -> &'static str {
        "a_lat_max"
    }

    fn cap(&self, r: &RateBounds) -> f64 {
        let rate = (r.ds_du * r.dtheta_du).magnitude();
        if rate == 0.0 {
            f64::INFINITY
        } else {
            self.0 / rate
        }
    }
}
