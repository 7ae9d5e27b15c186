//! Geometric paths: a curve in the plane with a heading, under a parameter u.
//!
//! A path need not be parameterized by arc length (a flat trajectory's parameter is its
//! time), so a point carries ds/du and dθ/du; the curvature is κ = (dθ/du)/(ds/du). This is
//! the form time scaling needs: along a timing law u(t), V = (ds/du)·u̇ and ω = (dθ/du)·u̇,
//! regular even where the path's parameterization comes to rest (ds/du = 0).

use crate::error::{count_in, finite, finite_each, magnitude, Error, Result};
use crate::geometry::unwrap_near;
use crate::interval::{cos_range, sin_range, Interval};
use crate::quadrature::{uniform_knots, Cumulative};

mod curvature;
mod spline;

pub use curvature::{CurvaturePath, Piece};
pub use spline::SplinePath;

/// A point of a path with the derivatives a timing law needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathPoint {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading θ \[rad\], continuous along the path.
    pub theta: f64,
    /// dz/du, z = (x, y): (ds/du)(cos θ, sin θ), which a curve given by its derivatives has
    /// without an angle.
    pub dz_du: [f64; 2],
    /// d²z/du².
    pub d2z_du2: [f64; 2],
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

/// Enclosures of a path's derivatives over an interval of its parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateBounds {
    /// ds/du.
    pub ds_du: Interval,
    /// d²s/du².
    pub d2s_du2: Interval,
    /// dθ/du.
    pub dtheta_du: Interval,
    /// d²θ/du².
    pub d2theta_du2: Interval,
}

impl RateBounds {
    /// The bounds of a single point's rates.
    pub fn at(p: &PathRates) -> Self {
        RateBounds {
            ds_du: Interval::point(p.ds_du),
            d2s_du2: Interval::point(p.d2s_du2),
            dtheta_du: Interval::point(p.dtheta_du),
            d2theta_du2: Interval::point(p.d2theta_du2),
        }
    }

    /// The smallest bounds holding both.
    pub fn hull(self, other: RateBounds) -> Self {
        RateBounds {
            ds_du: self.ds_du.hull(other.ds_du),
            d2s_du2: self.d2s_du2.hull(other.d2s_du2),
            dtheta_du: self.dtheta_du.hull(other.dtheta_du),
            d2theta_du2: self.d2theta_du2.hull(other.d2theta_du2),
        }
    }

    fn is_finite(&self) -> bool {
        [self.ds_du, self.d2s_du2, self.dtheta_du, self.d2theta_du2].iter().all(|r| r.is_finite())
    }
}

impl PathRates {
    /// Curvature κ = dθ/ds = θ′/σ [1/m] and dκ/ds = (θ″σ − θ′σ′)/σ³ [1/m²]. Where the
    /// parameterization is at rest (σ = 0, or below the normal floats, where 1/σ overflows)
    /// they are infinite if the heading turns there, and 0 if it does not.
    pub fn curvature(&self) -> [f64; 2] {
        let (sigma, turn) = (self.ds_du, self.dtheta_du);
        if sigma.abs() < f64::MIN_POSITIVE {
            let at_rest = |num: f64| if num == 0.0 { 0.0 } else { num / sigma };
            return [at_rest(turn), at_rest(-turn * self.d2s_du2)];
        }
        // One factor 1/σ at a time: σ³ underflows where the parameter is slow (a figure eight
        // of 1e-100 m run in 1e12 s), the geometry does not.
        let inverse = 1.0 / sigma;
        let kappa = turn * inverse;
        [kappa, (self.d2theta_du2 * inverse - kappa * (self.d2s_du2 * inverse)) * inverse]
    }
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

    /// The position and heading `[x, y, θ]` at u, as [`Path::point`] gives them; a path may
    /// compute them faster than the whole point.
    fn pose(&self, u: f64) -> [f64; 3] {
        let p = self.point(u);
        [p.x, p.y, p.theta]
    }

    /// The position `[x, y]` at u, as [`Path::point`] gives it; a path may compute it faster.
    fn position(&self, u: f64) -> [f64; 2] {
        let [x, y, _] = self.pose(u);
        [x, y]
    }

    /// The position `[x, y]` and ds/du at u, as [`Path::point`] gives them, without the
    /// heading; a path may compute them faster.
    fn position_and_rate(&self, u: f64) -> ([f64; 2], f64) {
        let p = self.point(u);
        ([p.x, p.y], p.ds_du)
    }

    /// The derivatives at each parameter of `u`, appended to `out` (one dynamic call for all).
    fn extend_rates(&self, u: &[f64], out: &mut Vec<PathRates>) {
        out.extend(u.iter().map(|&u| self.rates(u)));
    }

    /// Whether the parameter is the arc length itself (ds/du = 1), so that s = u − u0.
    fn by_arc_length(&self) -> bool {
        false
    }

    /// Parameters inside the domain, increasing, where the derivatives may jump (a spline's
    /// knots, where its third derivative does; a clothoid's ends). A timing grid puts knots
    /// there, so that each of its intervals lies on one smooth piece.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Enclosures of the rates over [u0, u1], or `None` when the path cannot bound them there
    /// (the time scaling then holds its bounds at the knots only, and says so).
    fn rate_bounds(&self, _u0: f64, _u1: f64) -> Option<RateBounds> {
        None
    }
}

/// The hull of `piece(a, b)` over the pieces of [u0, u1] cut at `breakpoints` (increasing),
/// for a path whose enclosure holds on one smooth piece.
pub(crate) fn across_pieces(
    breakpoints: &[f64],
    (u0, u1): (f64, f64),
    piece: impl Fn(f64, f64) -> Option<RateBounds>,
) -> Option<RateBounds> {
    let inside = &breakpoints[breakpoints.partition_point(|&b| b <= u0)..breakpoints.partition_point(|&b| b < u1)];
    let mut hull: Option<RateBounds> = None;
    let mut from = u0;
    for &to in inside.iter().chain(std::iter::once(&u1)) {
        let bounds = piece(from, to)?;
        hull = Some(hull.map_or(bounds, |h| h.hull(bounds)));
        from = to;
    }
    hull
}

/// The rates of a planar curve whose velocity is dz/du = m(u)·q(u), m ≥ 0 a scalar factor
/// that may vanish (a rest point of the parameterization) and q ≠ 0: σ = m|q|,
/// σ′ = ṁ|q| + m(q·q′)/|q|, θ′ = (q × q′)/|q|², θ″ = (q × q″)/|q|² − 2(q × q′)(q·q′)/|q|⁴,
/// regular where m = 0. With m = 1 and q = ż these are the flatness formulas V = |ż|,
/// a = (ż·z̈)/V, ω = (ż × z̈)/V² of the unicycle.
pub fn curve_rates(m: f64, m_rate: f64, q: [f64; 2], qd: [f64; 2], qdd: [f64; 2]) -> PathRates {
    let norm2 = q[0] * q[0] + q[1] * q[1];
    let (norm, inv_norm2) = (norm2.sqrt(), 1.0 / norm2);
    let cross = q[0] * qd[1] - q[1] * qd[0];
    let dot = q[0] * qd[0] + q[1] * qd[1];
    let dtheta_du = cross * inv_norm2;
    PathRates {
        ds_du: curve_speed(m, q),
        d2s_du2: m_rate * norm + m * dot * norm * inv_norm2,
        dtheta_du,
        d2theta_du2: ((q[0] * qdd[1] - q[1] * qdd[0]) - 2.0 * dtheta_du * dot) * inv_norm2,
    }
}

/// σ = m|q| of [`curve_rates`] alone.
pub fn curve_speed(m: f64, q: [f64; 2]) -> f64 {
    m * (q[0] * q[0] + q[1] * q[1]).sqrt()
}

/// Enclosures of [`curve_rates`] from enclosures of m, ṁ, q, q′ and q″ over an interval;
/// `None` where q may vanish or a bound is not finite.
pub fn curve_rate_bounds(
    m: Interval,
    m_rate: Interval,
    q: [Interval; 2],
    qd: [Interval; 2],
    qdd: [Interval; 2],
) -> Option<RateBounds> {
    let norm2 = q[0].square() + q[1].square();
    let inv_norm2 = norm2.recip_positive()?;
    let norm = norm2.sqrt();
    let inv_norm = norm.recip_positive()?;
    let cross = q[0] * qd[1] - q[1] * qd[0];
    let dot = q[0] * qd[0] + q[1] * qd[1];
    let dtheta_du = cross * inv_norm2;
    let bounds = RateBounds {
        ds_du: m * norm,
        d2s_du2: m_rate * norm + m * dot * inv_norm,
        dtheta_du,
        d2theta_du2: ((q[0] * qdd[1] - q[1] * qdd[0]) - dtheta_du * dot * 2.0) * inv_norm2,
    };
    bounds.is_finite().then_some(bounds)
}

/// The point at u of a regular curve (m = 1) from its derivatives `[z, ż, z̈, z⃛]` and the
/// table of its continuous heading.
pub fn curve_point(d: [[f64; 2]; 4], heading: &HeadingTable, u: f64) -> PathPoint {
    let r = curve_rates(1.0, 0.0, d[1], d[2], d[3]);
    PathPoint {
        x: d[0][0],
        y: d[0][1],
        theta: heading.heading(u, d[1]),
        dz_du: d[1],
        d2z_du2: d[2],
        ds_du: r.ds_du,
        d2s_du2: r.d2s_du2,
        dtheta_du: r.dtheta_du,
        d2theta_du2: r.d2theta_du2,
    }
}

/// The heading table of a regular curve given by its derivatives `[z, ż, z̈, z⃛](u)`, from
/// `start` \[rad\]; its turn rate is bounded from `samples` uniform samples. `None` when a
/// sampled turn rate is not finite (a scale beyond double precision) or too large to tabulate.
pub fn curve_heading(
    derivatives: &dyn Fn(f64) -> [[f64; 2]; 4],
    domain: (f64, f64),
    start: f64,
    samples: usize,
) -> Option<HeadingTable> {
    let max_rate = uniform_knots(domain, samples)
        .map(|u| {
            let d = derivatives(u);
            curve_rates(1.0, 0.0, d[1], d[2], d[3]).dtheta_du.abs()
        })
        .try_fold(0.0, |peak: f64, rate| rate.is_finite().then(|| peak.max(rate)))?;
    HeadingTable::new(domain, start, &|u| derivatives(u)[1], max_rate)
}

/// The continuous heading of a direction field over a domain: unwrapped headings θ_k (with
/// their cos and sin) at uniform knots, close enough that the heading turns by less than π/4
/// between two. The heading at u is θ_k plus the turn from the nearest knot's direction to
/// u's, an angle within π/8: an atan, with no quadrant or branch to resolve.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingTable {
    start: f64,
    /// Knots per unit of u.
    density: f64,
    /// θ_k, cos θ_k, sin θ_k.
    knots: Vec<[f64; 3]>,
}

impl HeadingTable {
    /// The table of the direction `direction(u)` (a non-zero vector) unwrapped from `start`
    /// \[rad\] at u0; `max_rate` bounds |dθ/du| on the domain. `None` when the heading turns so
    /// much that the table would need more than [`crate::error::MAX_STEPS`] intervals.
    pub fn new(domain: (f64, f64), start: f64, direction: &dyn Fn(f64) -> [f64; 2], max_rate: f64) -> Option<Self> {
        let span = domain.1 - domain.0;
        let intervals = (max_rate * span / (std::f64::consts::PI / 4.0)).ceil().max(128.0);
        if intervals.is_nan() || intervals > crate::error::MAX_STEPS as f64 {
            return None;
        }
        let intervals = intervals as usize;
        let mut knots = Vec::with_capacity(intervals + 1);
        let mut previous = start;
        for u in uniform_knots(domain, intervals) {
            let [x, y] = direction(u);
            let raw = libm::atan2(y, x);
            let (sin, cos) = libm::sincos(raw);
            previous = unwrap_near(raw, previous);
            knots.push([previous, cos, sin]);
        }
        Some(HeadingTable { start: domain.0, density: intervals as f64 / span, knots })
    }

    /// The first u where the direction turns by more than π/2 from one knot to the next, faster
    /// than the table's rate bound allows: a cusp, where the direction reverses (it passes
    /// through 0), and the heading of the motion jumps by π.
    pub fn reversal(&self) -> Option<f64> {
        let k = self.knots.windows(2).position(|w| (w[1][0] - w[0][0]).abs() > std::f64::consts::FRAC_PI_2)?;
        Some(self.start + (k as f64 + 0.5) / self.density)
    }

    /// The continuous heading \[rad\] at u of `direction`, the field's (non-zero) vector there.
    pub fn heading(&self, u: f64, direction: [f64; 2]) -> f64 {
        // The conversion truncates toward 0 and saturates (NaN to 0): the nearest knot.
        let k = (((u - self.start) * self.density + 0.5) as usize).min(self.knots.len() - 1);
        let [theta, cos, sin] = self.knots[k];
        let [x, y] = direction;
        let (cross, dot) = (cos * y - sin * x, cos * x + sin * y);
        // Within π/2 of the knot (always, but for a turn rate sampled 4× too low) the turn is
        // an atan, which skips atan2's quadrants.
        theta + if dot > 0.0 { libm::atan(cross / dot) } else { libm::atan2(cross, dot) }
    }
}

/// A figure eight (a Lissajous curve 1:2) parameterized by time u ∈ [0, laps·period]:
/// x = cx + a sin(2πu/T), y = cy + (a/2) sin(4πu/T). It turns as much left as right in a lap,
/// so its heading repeats each lap and is tabulated over one.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureEight {
    centre: [f64; 2],
    size: f64,
    period: f64,
    duration: f64,
    heading: HeadingTable,
}

impl FigureEight {
    /// A figure eight of half-width `size` \[m\] > 0 run in `period` \[s\] > 0, `laps` ≥ 1 times.
    pub fn new(centre: [f64; 2], size: f64, period: f64, laps: usize) -> Result<Self> {
        finite_each("centre", &centre)?;
        magnitude("size", size, "m")?;
        magnitude("period", period, "s")?;
        count_in("laps", laps, 1.., "")?;
        let mut path = FigureEight {
            centre,
            size,
            period,
            duration: period * laps as f64,
            heading: HeadingTable { start: 0.0, density: 1.0, knots: vec![[0.0, 1.0, 0.0]] },
        };
        let start = path.derivatives(0.0)[1];
        path.heading = curve_heading(&|u| path.derivatives(u), (0.0, period), libm::atan2(start[1], start[0]), 512)
            .ok_or_else(|| {
                Error::Infeasible(format!(
                    "a figure eight of size={size:?} m in period={period:?} s turns at rates beyond double precision"
                ))
            })?;
        Ok(path)
    }

    /// z, ż, z̈, z⃛ at u.
    fn derivatives(&self, u: f64) -> [[f64; 2]; 4] {
        let (w, a) = (2.0 * std::f64::consts::PI / self.period, self.size);
        let (s1, c1) = libm::sincos(w * u);
        let (s2, c2) = libm::sincos(2.0 * w * u);
        [
            [self.centre[0] + a * s1, self.centre[1] + 0.5 * a * s2],
            [a * w * c1, a * w * c2],
            [-a * w * w * s1, -2.0 * a * w * w * s2],
            [-a * w.powi(3) * c1, -4.0 * a * w.powi(3) * c2],
        ]
    }
}

impl Path for FigureEight {
    fn domain(&self) -> (f64, f64) {
        (0.0, self.duration)
    }

    fn point(&self, u: f64) -> PathPoint {
        let u = u.clamp(0.0, self.duration);
        curve_point(self.derivatives(u), &self.heading, u % self.period)
    }

    fn rates(&self, u: f64) -> PathRates {
        let d = self.derivatives(u.clamp(0.0, self.duration));
        curve_rates(1.0, 0.0, d[1], d[2], d[3])
    }

    /// From the exact ranges of the sines and cosines of ż, z̈, z⃛ over [u0, u1].
    fn rate_bounds(&self, u0: f64, u1: f64) -> Option<RateBounds> {
        let (w, a) = (2.0 * std::f64::consts::PI / self.period, self.size);
        let (s1, c1) = (sin_range(w * u0, w * u1), cos_range(w * u0, w * u1));
        let (s2, c2) = (sin_range(2.0 * w * u0, 2.0 * w * u1), cos_range(2.0 * w * u0, 2.0 * w * u1));
        let one = Interval::point(1.0);
        let q = [c1 * (a * w), c2 * (a * w)];
        let qd = [s1 * (-a * w * w), s2 * (-2.0 * a * w * w)];
        let qdd = [c1 * (-a * w.powi(3)), c2 * (-4.0 * a * w.powi(3))];
        curve_rate_bounds(one, Interval::point(0.0), q, qd, qdd)
    }
}

/// A straight segment by arc length, from (x, y) along heading θ for `length` \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    x: f64,
    y: f64,
    theta: f64,
    length: f64,
}

impl Segment {
    /// A segment of `length` \[m\] > 0 from (x, y) \[m\] along θ \[rad\].
    pub fn new(x: f64, y: f64, theta: f64, length: f64) -> Result<Self> {
        finite_each("start", &[x, y, theta])?;
        Ok(Segment { x, y, theta, length: magnitude("length", length, "m")? })
    }
}

impl Path for Segment {
    fn domain(&self) -> (f64, f64) {
        (0.0, self.length)
    }

    fn point(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.length);
        let (sin, cos) = libm::sincos(self.theta);
        PathPoint {
            x: self.x + s * cos,
            y: self.y + s * sin,
            theta: self.theta,
            dz_du: [cos, sin],
            ds_du: 1.0,
            ..Default::default()
        }
    }

    fn by_arc_length(&self) -> bool {
        true
    }

    fn rate_bounds(&self, _u0: f64, _u1: f64) -> Option<RateBounds> {
        Some(RateBounds::at(&self.rates(0.0)))
    }
}

/// A circular arc by arc length: centre, radius \[m\], start angle on the circle \[rad\] and
/// signed swept angle \[rad\] (> 0 counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircularArc {
    centre: [f64; 2],
    radius: f64,
    start_angle: f64,
    sweep: f64,
}

impl CircularArc {
    /// An arc of `radius` > 0 \[m\] sweeping `sweep` ≠ 0 \[rad\] from `start_angle` \[rad\].
    pub fn new(centre: [f64; 2], radius: f64, start_angle: f64, sweep: f64) -> Result<Self> {
        finite_each("centre", &centre)?;
        finite("start_angle", start_angle)?;
        magnitude("radius", radius, "m")?;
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
        let (sin, cos) = libm::sincos(angle);
        PathPoint {
            x: self.centre[0] + self.radius * cos,
            y: self.centre[1] + self.radius * sin,
            theta: angle + turn * std::f64::consts::FRAC_PI_2,
            dz_du: [-turn * sin, turn * cos],
            d2z_du2: [-cos / self.radius, -sin / self.radius],
            ds_du: 1.0,
            d2s_du2: 0.0,
            dtheta_du: turn / self.radius,
            d2theta_du2: 0.0,
        }
    }

    fn by_arc_length(&self) -> bool {
        true
    }

    fn rate_bounds(&self, _u0: f64, _u1: f64) -> Option<RateBounds> {
        Some(RateBounds::at(&self.rates(0.0)))
    }
}

/// Arc length s(u) of a path and its inverse u(s): the parameter itself on a path by arc
/// length, a quadrature table otherwise.
#[derive(Debug, Clone, PartialEq)]
pub enum ArcLength {
    /// s = u − u0 on [u0, u1].
    Parameter((f64, f64)),
    /// s(u) by Gauss–Legendre quadrature of ds/du.
    Table(Cumulative),
}

impl ArcLength {
    /// Knot intervals of the table.
    pub const INTERVALS: usize = 256;

    /// The arc length of `path`.
    pub fn new(path: &dyn Path) -> Self {
        if path.by_arc_length() {
            ArcLength::Parameter(path.domain())
        } else {
            ArcLength::Table(Cumulative::new(&|u| path.rates(u).ds_du, path.domain(), Self::INTERVALS))
        }
    }

    /// Total length L \[m\].
    pub fn length(&self) -> f64 {
        match self {
            ArcLength::Parameter((u0, u1)) => u1 - u0,
            ArcLength::Table(table) => table.total(),
        }
    }

    /// s(u) \[m\].
    pub fn s_at(&self, path: &dyn Path, u: f64) -> f64 {
        match self {
            ArcLength::Parameter((u0, u1)) => u.clamp(*u0, *u1) - u0,
            ArcLength::Table(table) => table.at(&|u| path.rates(u).ds_du, u),
        }
    }

    /// u(s): the parameter at arc length s \[m\].
    pub fn u_at(&self, path: &dyn Path, s: f64) -> f64 {
        match self {
            ArcLength::Parameter((u0, u1)) => (u0 + s).clamp(*u0, *u1),
            ArcLength::Table(table) => table.inverse(&|u| path.rates(u).ds_du, s),
        }
    }
}
