//! A C² cubic spline through waypoints, parameterized by chord length.

use super::{across_pieces, curve_heading, curve_point, curve_rate_bounds, curve_rates};
use super::{HeadingTable, Path, PathPoint, PathRates, RateBounds};
use crate::error::{coordinate, count_in, finite, Error, Result};
use crate::interval::{taylor, Interval};
use crate::quadrature::knot_interval;

/// A C² cubic spline through waypoints, parameterized by chord length u \[m\]. At each end the
/// tangent is given by a heading (clamped) or left free (natural: no curvature there).
#[derive(Debug, Clone, PartialEq)]
pub struct SplinePath {
    knots: Vec<f64>,
    points: Vec<[f64; 2]>,
    /// Second derivatives at the knots.
    curvature: Vec<[f64; 2]>,
    heading: HeadingTable,
}

impl SplinePath {
    /// The spline through `points` (≥ 2, consecutive ones distinct, coordinates within
    /// ±1e100 m) leaving along `start_heading` and arriving along `goal_heading` \[rad\], each
    /// `None` for a free end.
    pub fn new(points: Vec<[f64; 2]>, start_heading: Option<f64>, goal_heading: Option<f64>) -> Result<Self> {
        count_in("points", points.len(), 2.., "waypoints")?;
        for (i, p) in points.iter().enumerate() {
            coordinate(&format!("points[{i}][0]"), p[0])?;
            coordinate(&format!("points[{i}][1]"), p[1])?;
        }
        for (name, heading) in [("start_heading", start_heading), ("goal_heading", goal_heading)] {
            heading.map(|h| finite(name, h)).transpose()?;
        }
        let mut knots = vec![0.0];
        for w in points.windows(2) {
            let chord = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            // Closer than 1e-100 m is the same point: its spline's derivatives overflow.
            if chord.is_nan() || chord < 1.0 / crate::error::LARGEST {
                return Err(Error::Infeasible(format!(
                    "two consecutive waypoints coincide at ({:?}, {:?})",
                    w[0][0], w[0][1]
                )));
            }
            knots.push(knots.last().copied().unwrap_or(0.0) + chord);
        }
        let slope = |h: Option<f64>| h.map(|h| [libm::cos(h), libm::sin(h)]);
        let ends = [slope(start_heading), slope(goal_heading)];
        let mut curvature = vec![[0.0; 2]; points.len()];
        for axis in 0..2 {
            let values: Vec<f64> = points.iter().map(|p| p[axis]).collect();
            let m = second_derivatives(&knots, &values, ends.map(|e| e.map(|d| d[axis])));
            for (c, v) in curvature.iter_mut().zip(m) {
                c[axis] = v;
            }
        }
        let mut path = SplinePath {
            knots,
            points,
            curvature,
            heading: HeadingTable::new((0.0, 1.0), 0.0, &|_| [1.0, 0.0], 0.0)
                .expect("a constant heading needs 128 intervals"),
        };
        path.refuse_reversals()?;
        let tangent = path.derivatives(0.0)[1];
        let start = start_heading.unwrap_or(libm::atan2(tangent[1], tangent[0]));
        path.heading = curve_heading(&|u| path.derivatives(u), path.domain(), start, 64 * path.points.len())
            .ok_or_else(|| Error::Infeasible("the spline through the waypoints stops or turns in place".into()))?;
        Ok(path)
    }

    /// Refuses a spline that stops or doubles back (a cusp: S′ = 0, where the heading flips and
    /// a unicycle would have to stop and turn in place): its tangent sampled 64 times per piece
    /// may neither vanish nor turn by more than a right angle between two samples.
    fn refuse_reversals(&self) -> Result<()> {
        const SAMPLES: usize = 64;
        for i in 0..self.knots.len() - 1 {
            let (a, b) = (self.knots[i], self.knots[i + 1]);
            let mut previous: Option<[f64; 2]> = None;
            for k in 0..=SAMPLES {
                let u = a + (b - a) * k as f64 / SAMPLES as f64;
                let d = self.derivatives_on(i, u);
                let tangent = d[1];
                let norm = tangent[0].hypot(tangent[1]);
                let turned = previous.is_some_and(|p| p[0] * tangent[0] + p[1] * tangent[1] <= 0.0);
                if norm.is_nan() || norm <= 1e-9 || turned {
                    return Err(Error::Infeasible(format!(
                        "the spline through the waypoints stops or doubles back near ({:?}, {:?}): a unicycle \
                         would have to turn in place there; space the waypoints out or give the path in pieces",
                        d[0][0], d[0][1]
                    )));
                }
                previous = Some(tangent);
            }
        }
        Ok(())
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The chord-length parameter of each waypoint \[m\].
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The position S(u) \[m\].
    pub fn position(&self, u: f64) -> [f64; 2] {
        self.derivatives(u)[0]
    }

    /// The index of the piece [knot_i, knot_{i+1}] holding u.
    fn piece(&self, u: f64) -> usize {
        knot_interval(&self.knots, u)
    }

    /// S, S′, S″, S‴ at u (clamped to the domain) on the piece `i`.
    #[allow(clippy::needless_range_loop)] // one index runs over x and y of four arrays
    fn derivatives_on(&self, i: usize, u: f64) -> [[f64; 2]; 4] {
        let u = u.clamp(0.0, self.knots[self.knots.len() - 1]);
        let h = self.knots[i + 1] - self.knots[i];
        let (a, b) = (self.knots[i + 1] - u, u - self.knots[i]);
        let mut out = [[0.0; 2]; 4];
        for axis in 0..2 {
            let (m0, m1) = (self.curvature[i][axis], self.curvature[i + 1][axis]);
            let (c0, c1) = (self.points[i][axis] / h - m0 * h / 6.0, self.points[i + 1][axis] / h - m1 * h / 6.0);
            out[0][axis] = m0 * a.powi(3) / (6.0 * h) + m1 * b.powi(3) / (6.0 * h) + c0 * a + c1 * b;
            out[1][axis] = -m0 * a * a / (2.0 * h) + m1 * b * b / (2.0 * h) - c0 + c1;
            out[2][axis] = (m0 * a + m1 * b) / h;
            out[3][axis] = (m1 - m0) / h;
        }
        out
    }

    fn derivatives(&self, u: f64) -> [[f64; 2]; 4] {
        self.derivatives_on(self.piece(u), u)
    }
}

/// Second derivatives of the cubic spline through (knots, values) with end slopes `ends`
/// (`None`: a natural end, second derivative 0): the tridiagonal system by the Thomas
/// algorithm.
fn second_derivatives(knots: &[f64], values: &[f64], ends: [Option<f64>; 2]) -> Vec<f64> {
    let n = knots.len();
    let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|i| (values[i + 1] - values[i]) / h[i]).collect();
    let (mut sub, mut diag, mut sup, mut rhs) = (vec![0.0; n], vec![1.0; n], vec![0.0; n], vec![0.0; n]);
    if let Some(d0) = ends[0] {
        (diag[0], sup[0], rhs[0]) = (2.0 * h[0], h[0], 6.0 * (slope[0] - d0));
    }
    for i in 1..n - 1 {
        sub[i] = h[i - 1];
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        sup[i] = h[i];
        rhs[i] = 6.0 * (slope[i] - slope[i - 1]);
    }
    if let Some(d1) = ends[1] {
        (sub[n - 1], diag[n - 1], rhs[n - 1]) = (h[n - 2], 2.0 * h[n - 2], 6.0 * (d1 - slope[n - 2]));
    }
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
    }
    m
}

impl Path for SplinePath {
    fn domain(&self) -> (f64, f64) {
        (0.0, *self.knots.last().unwrap_or(&0.0))
    }

    fn point(&self, u: f64) -> PathPoint {
        curve_point(self.derivatives(u), &self.heading, u)
    }

    fn rates(&self, u: f64) -> PathRates {
        let d = self.derivatives(u);
        curve_rates(1.0, 0.0, d[1], d[2], d[3])
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.knots[1..self.knots.len() - 1].to_vec()
    }

    /// On each piece S′ is a quadratic: its Taylor expansion at the middle of the interval.
    fn rate_bounds(&self, u0: f64, u1: f64) -> Option<RateBounds> {
        across_pieces(&self.knots[1..self.knots.len() - 1], (u0, u1), |a, b| {
            let (c, r) = (0.5 * (a + b), 0.5 * (b - a));
            let d = self.derivatives_on(self.piece(c), c);
            let axis = |k: usize| taylor(&[d[1][k], d[2][k], 0.5 * d[3][k]], r);
            let ([qx, qdx, qddx], [qy, qdy, qddy]) = (axis(0), axis(1));
            let one = Interval::point(1.0);
            curve_rate_bounds(one, Interval::point(0.0), [qx, qy], [qdx, qdy], [qddx, qddy])
        })
    }
}
