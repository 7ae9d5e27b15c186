//! Geometric paths: a curve in the plane with a heading, under a parameter u.
//!
//! A path need not be parameterized by arc length (a flat trajectory's parameter is its
//! time), so a point carries ds/du and dθ/du; the curvature is κ = (dθ/du)/(ds/du). This is
//! the form time scaling needs: along a timing law u(t), V = (ds/du)·u̇ and ω = (dθ/du)·u̇,
//! regular even where the path's parameterization comes to rest (ds/du = 0).

use crate::error::{positive, Error, Result};

/// A point of a path with the derivatives a timing law needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathPoint {
    /// x [m].
    pub x: f64,
    /// y [m].
    pub y: f64,
    /// Heading θ [rad], continuous along the path.
    pub theta: f64,
    /// ds/du, s the arc length [m per unit of u].
    pub ds_du: f64,
    /// d²s/du².
    pub d2s_du2: f64,
    /// dθ/du [rad per unit of u].
    pub dtheta_du: f64,
    /// d²θ/du².
    pub d2theta_du2: f64,
}

impl PathPoint {
    /// Curvature κ = dθ/ds [1/m] (infinite where ds/du = 0 and dθ/du ≠ 0).
    pub fn curvature(&self) -> f64 {
        self.dtheta_du / self.ds_du
    }
}

/// A geometric path over the parameter interval `domain()`.
pub trait Path: Send + Sync {
    /// The parameter interval (u0, u1).
    fn domain(&self) -> (f64, f64);
    /// The point at parameter u (clamped to the domain).
    fn point(&self, u: f64) -> PathPoint;
}

/// A straight segment by arc length, from (x, y) along heading θ for `length` [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    x: f64,
    y: f64,
    theta: f64,
    length: f64,
}

impl Segment {
    /// A segment of `length` [m] > 0 from (x, y) [m] along θ [rad].
    pub fn new(x: f64, y: f64, theta: f64, length: f64) -> Result<Self> {
        Ok(Segment { x, y, theta, length: positive("length", length, "m")? })
    }
}

impl Path for Segment {
    fn domain(&self) -> (f64, f64) {
        (0.0, self.length)
    }

    fn point(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.length);
        let (sin, cos) = self.theta.sin_cos();
        PathPoint { x: self.x + s * cos, y: self.y + s * sin, theta: self.theta, ds_du: 1.0, ..Default::default() }
    }
}

/// A circular arc by arc length: centre, radius [m], start angle on the circle [rad] and
/// signed swept angle [rad] (> 0 counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircularArc {
    centre: [f64; 2],
    radius: f64,
    start_angle: f64,
    sweep: f64,
}

impl CircularArc {
    /// An arc of `radius` > 0 [m] sweeping `sweep` ≠ 0 [rad] from `start_angle` [rad].
    pub fn new(centre: [f64; 2], radius: f64, start_angle: f64, sweep: f64) -> Result<Self> {
        positive("radius", radius, "m")?;
        if !(sweep.is_finite() && sweep != 0.0) {
            return Err(Error::invalid("sweep", sweep, "finite and != 0 [rad]"));
        }
        Ok(CircularArc { centre, radius, start_angle, sweep })
    }
}

impl Path for CircularArc {
    fn domain(&self) -> (f64, f64) {
        (0.0, self.radius * self.sweep.abs())
    }

    fn point(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.domain().1);
        let turn = self.sweep.signum();
        let angle = self.start_angle + turn * s / self.radius;
        let (sin, cos) = angle.sin_cos();
        PathPoint {
            x: self.centre[0] + self.radius * cos,
            y: self.centre[1] + self.radius * sin,
            theta: angle + turn * std::f64::consts::FRAC_PI_2,
            ds_du: 1.0,
            d2s_du2: 0.0,
            dtheta_du: turn / self.radius,
            d2theta_du2: 0.0,
        }
    }
}

/// Gauss–Legendre nodes on [-1, 1] and weights, 5 points (exact to degree 9).
const GAUSS_NODES: [f64; 5] = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
const GAUSS_WEIGHTS: [f64; 5] = [0.236_926_885_056_189, 0.478_628_670_499_366, 0.568_888_888_888_889, 0.478_628_670_499_366, 0.236_926_885_056_189];

/// Arc length s(u) of a path, tabulated by Gauss–Legendre quadrature, and its inverse u(s).
#[derive(Debug, Clone, PartialEq)]
pub struct ArcLength {
    knots: Vec<f64>,
    lengths: Vec<f64>,
}

impl ArcLength {
    /// Knot intervals of the table.
    const INTERVALS: usize = 256;

    /// Tabulates the arc length of `path`.
    pub fn new(path: &dyn Path) -> Self {
        let (u0, u1) = path.domain();
        let n = Self::INTERVALS;
        let knots: Vec<f64> = (0..=n).map(|k| u0 + (u1 - u0) * k as f64 / n as f64).collect();
        let mut lengths = Vec::with_capacity(n + 1);
        lengths.push(0.0);
        for w in knots.windows(2) {
            let last = *lengths.last().unwrap_or(&0.0);
            lengths.push(last + Self::integrate(path, w[0], w[1]));
        }
        ArcLength { knots, lengths }
    }

    fn integrate(path: &dyn Path, a: f64, b: f64) -> f64 {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        GAUSS_NODES.iter().zip(GAUSS_WEIGHTS).map(|(x, w)| w * path.point(mid + half * x).ds_du).sum::<f64>() * half
    }

    /// Total length L [m].
    pub fn length(&self) -> f64 {
        *self.lengths.last().unwrap_or(&0.0)
    }

    fn interval(&self, values: &[f64], value: f64) -> usize {
        values.partition_point(|&v| v <= value).clamp(1, values.len() - 1) - 1
    }

    /// s(u) [m].
    pub fn s_at(&self, path: &dyn Path, u: f64) -> f64 {
        let k = self.interval(&self.knots, u);
        self.lengths[k] + Self::integrate(path, self.knots[k], u)
    }

    /// u(s): the parameter at arc length s, by Newton's method safeguarded by bisection.
    pub fn u_at(&self, path: &dyn Path, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        let k = self.interval(&self.lengths, s);
        let (mut lo, mut hi) = (self.knots[k], self.knots[k + 1]);
        let fraction = (s - self.lengths[k]) / (self.lengths[k + 1] - self.lengths[k]).max(f64::MIN_POSITIVE);
        let mut u = lo + fraction.clamp(0.0, 1.0) * (hi - lo);
        for _ in 0..50 {
            let residual = self.s_at(path, u) - s;
            if residual.abs() <= 1e-13 * self.length().max(1.0) {
                break;
            }
            if residual > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let newton = u - residual / path.point(u).ds_du;
            u = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        }
        u
    }
}
