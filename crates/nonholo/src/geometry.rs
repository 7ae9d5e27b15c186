//! Poses, angle wrapping, frame transforms (REP 103: x forward, y left, θ counter-clockwise).

use std::f64::consts::PI;

/// Wraps an angle to [-π, π) \[rad\].
pub fn wrap_angle(angle: f64) -> f64 {
    let wrapped = angle - 2.0 * PI * ((angle + PI) / (2.0 * PI)).floor();
    // Rounding can land exactly on +π; keep the half-open interval.
    if wrapped >= PI {
        wrapped - 2.0 * PI
    } else {
        wrapped
    }
}

/// The representative of `angle` (mod 2π) nearest to `reference` \[rad\]: unwrapping.
pub fn unwrap_near(angle: f64, reference: f64) -> f64 {
    reference + wrap_angle(angle - reference)
}

/// A planar pose: position \[m\] and heading θ \[rad\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\], counter-clockwise from +x.
    pub theta: f64,
}

impl Pose {
    /// A pose from its components.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }

    /// This pose expressed in the frame of `frame` (a translation, then a rotation by
    /// −frame.θ); the heading is wrapped to [-π, π).
    pub fn relative_to(&self, frame: &Pose) -> Pose {
        let (s, c) = frame.theta.sin_cos();
        let (dx, dy) = (self.x - frame.x, self.y - frame.y);
        Pose::new(c * dx + s * dy, -s * dx + c * dy, wrap_angle(self.theta - frame.theta))
    }
}
