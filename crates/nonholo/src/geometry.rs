//! Poses, angle wrapping, frame transforms (REP 103: x forward, y left, θ counter-clockwise).

use std::f64::consts::PI;

/// Wraps an angle to [-π, π) \[rad\]. The remainder by 2π is exact at any magnitude (a run
/// under huge noise can turn the robot through 1e298 rad; subtracting a rounded multiple of 2π
/// there left garbage of that size). Within one turn the remainder is the angle itself, and
/// the (software) remainder is not computed.
pub fn wrap_angle(angle: f64) -> f64 {
    let turn = 2.0 * PI;
    let r = if angle.abs() < turn { angle } else { angle % turn };
    if r >= PI {
        r - turn
    } else if r < -PI {
        r + turn
    } else {
        r
    }
}

/// √(x² + y²): the square root of the sum of squares where that neither overflows nor loses
/// precision to underflow (within an ulp of `hypot`, and four to five times faster than
/// glibc's), `hypot` beyond and for zero, infinities and NaN.
pub fn norm(x: f64, y: f64) -> f64 {
    match norm_direct(x, y) {
        (norm, true) => norm,
        _ => x.hypot(y),
    }
}

/// √(x² + y²) by the square root of the sum of squares, and whether that is [`norm`] (the
/// sum neither overflows nor underflows); a value and a flag, so that a loop over lanes
/// vectorizes.
#[inline(always)]
pub(crate) fn norm_direct(x: f64, y: f64) -> (f64, bool) {
    let squared = x * x + y * y;
    // Non-short-circuit: a branch would keep a loop over lanes from vectorizing.
    #[allow(clippy::manual_range_contains)]
    let holds = (squared >= 1e-290) & (squared < 1e290);
    (squared.sqrt(), holds)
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

    /// This pose expressed in the frame of `frame` ([`Frame::express`]).
    pub fn relative_to(&self, frame: &Pose) -> Pose {
        Frame::new(*frame).express(self)
    }

    /// The distance \[m\] and the |wrapped heading difference| \[rad\] from this pose to
    /// `other`: the one pose error of the project.
    pub fn error_to(&self, other: &Pose) -> [f64; 2] {
        [norm(self.x - other.x, self.y - other.y), wrap_angle(self.theta - other.theta).abs()]
    }

    /// [`Pose::error_to`] where the distance needs no `hypot` and the heading difference is
    /// within a turn, and whether those hold (the errors are not meaningful where they do not):
    /// selects and a square root, a value and a flag rather than an Option so that a loop over
    /// lanes vectorizes.
    #[inline(always)]
    pub(crate) fn error_direct(&self, other: &Pose) -> ([f64; 2], bool) {
        let heading = self.theta - other.theta;
        let (distance, in_range) = norm_direct(self.x - other.x, self.y - other.y);
        // |wrap_angle(heading)| within a turn, by arithmetic on the comparisons (the same bits:
        // adding a zero changes at most the sign of a zero, which the absolute value drops).
        let turn = 2.0 * PI;
        let wrapped = heading - turn * f64::from(u8::from(heading >= PI)) + turn * f64::from(u8::from(heading < -PI));
        ([distance, wrapped.abs()], in_range & (heading.abs() < turn))
    }
}

/// A pose as a frame to express other poses in, its heading's sine and cosine computed once
/// (a goal that many states are compared with).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    origin: Pose,
    sin: f64,
    cos: f64,
}

impl Frame {
    /// The frame at `origin`.
    pub fn new(origin: Pose) -> Self {
        let (sin, cos) = libm::sincos(origin.theta);
        Frame { origin, sin, cos }
    }

    /// The frame at `origin` whose heading's (cos θ, sin θ) is `direction`, known without a
    /// sincos (a unit vector, to rounding).
    pub fn along(origin: Pose, direction: [f64; 2]) -> Self {
        Frame { origin, cos: direction[0], sin: direction[1] }
    }

    /// Its origin.
    pub fn origin(&self) -> Pose {
        self.origin
    }

    /// `pose` in this frame: a translation, then a rotation by −θ; the heading is wrapped to
    /// [-π, π).
    pub fn express(&self, pose: &Pose) -> Pose {
        let (s, c, o) = (self.sin, self.cos, self.origin);
        let (dx, dy) = (pose.x - o.x, pose.y - o.y);
        Pose::new(c * dx + s * dy, -s * dx + c * dy, wrap_angle(pose.theta - o.theta))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// The pose error's direct form is `error_to` to the bit wherever it says it holds (seeded
    /// poses, heading differences across ±π and beyond a turn, distances from 1e-160 to 1e160),
    /// and says so exactly where the sum of squares is in range and the heading within a turn.
    #[test]
    fn the_direct_pose_error_is_error_to_where_it_holds() {
        let mut rng = StdRng::seed_from_u64(29);
        for i in 0..200_000 {
            let scale = 10f64.powf(rng.random_range(-160.0..160.0));
            let a = Pose::new(
                rng.random_range(-1.0..1.0) * scale,
                rng.random_range(-1.0..1.0) * scale,
                rng.random_range(-8.0..8.0),
            );
            let heading = if i % 4 == 0 {
                a.theta + PI * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
            } else {
                rng.random_range(-8.0..8.0)
            };
            let b = Pose::new(0.0, 0.0, heading);
            let (direct, holds) = a.error_direct(&b);
            let squared = a.x * a.x + a.y * a.y;
            assert_eq!(
                holds,
                (1e-290..1e290).contains(&squared) && (a.theta - b.theta).abs() < 2.0 * PI,
                "{a:?} {b:?}"
            );
            if holds {
                let general = a.error_to(&b);
                assert_eq!(
                    [direct[0].to_bits(), direct[1].to_bits()],
                    [general[0].to_bits(), general[1].to_bits()],
                    "{a:?} {b:?}"
                );
            }
        }
    }

    /// `norm` is `hypot` within an ulp at every scale (seeded components from 1e-300 to 1e300,
    /// each side of the sum-of-squares range), and `hypot` itself at 0, ±inf and NaN.
    #[test]
    fn norm_is_hypot_within_an_ulp() {
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..200_000 {
            let scale = 10f64.powf(rng.random_range(-300.0..300.0));
            let spread = 10f64.powf(rng.random_range(-20.0..0.0));
            let (x, y) = (rng.random_range(-1.0..1.0) * scale, rng.random_range(-1.0..1.0) * scale * spread);
            let (ours, exact) = (norm(x, y), x.hypot(y));
            assert!((ours - exact).abs() <= f64::EPSILON * exact, "norm({x:e}, {y:e}) = {ours:e}, hypot {exact:e}");
        }
        for (x, y) in [(0.0, 0.0), (f64::INFINITY, f64::NAN), (f64::NAN, 1.0), (-f64::INFINITY, 2.0), (3.0, -4.0)] {
            assert_eq!(norm(x, y).to_bits(), x.hypot(y).to_bits(), "norm({x}, {y})");
        }
    }
}
