//! Geometric paths: a curve in the plane with a heading, under a parameter u.
//!
//! A path need not be parameterized by arc length (a flat trajectory's parameter is its
//! time), so a point carries ds/du and dθ/du; the curvature is κ = (dθ/du)/(ds/du). This is
//! the form time scaling needs: along a timing law u(t), V = (ds/du)·u̇ and ω = (dθ/du)·u̇,
//! regular even where the path's parameterization comes to rest (ds/du = 0).

use crate::error::{positive, Error, Result};
use crate::quadrature::Cumulative;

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

    /// The derivatives alone.
    pub fn rates(&self) -> PathRates {
        PathRates { ds_du: self.ds_du, d2s_du2: self.d2s_du2, dtheta_du: self.dtheta_du, d2theta_du2: self.d2theta_du2 }
    }
}

/// The derivatives of a path point, all a timing law's bounds depend on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathRates {
    /// ds/du.
    pub ds_du: f64,
    /// d²s/du².
    pub d2s_du2: f64,
    /// dθ/du.
    pub dtheta_du: f64,
    /// d²θ/du².
    pub d2theta_du2: f64,
}

/// A geometric path over the parameter interval `domain()`.
pub trait Path: Send + Sync {
    /// The parameter interval (u0, u1).
    fn domain(&self) -> (f64, f64);
    /// The point at parameter u (clamped to the domain).
    fn point(&self, u: f64) -> PathPoint;
    /// The derivatives at u; a path may compute them faster than the whole point.
    fn rates(&self, u: f64) -> PathRates {
        self.point(u).rates()
    }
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

/// Arc length s(u) of a path and its inverse u(s).
#[derive(Debug, Clone, PartialEq)]
pub struct ArcLength {
    table: Cumulative,
}

impl ArcLength {
    /// Knot intervals of the table.
    pub const INTERVALS: usize = 256;

    /// Tabulates the arc length of `path`.
    pub fn new(path: &dyn Path) -> Self {
        ArcLength { table: Cumulative::new(&|u| path.rates(u).ds_du, path.domain(), Self::INTERVALS) }
    }

    /// Total length L [m].
    pub fn length(&self) -> f64 {
        self.table.total()
    }

    /// s(u) [m].
    pub fn s_at(&self, path: &dyn Path, u: f64) -> f64 {
        self.table.at(&|u| path.rates(u).ds_du, u)
    }

    /// u(s): the parameter at arc length s [m].
    pub fn u_at(&self, path: &dyn Path, s: f64) -> f64 {
        self.table.inverse(&|u| path.rates(u).ds_du, s)
    }
}
