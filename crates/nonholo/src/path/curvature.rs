//! Paths given by their curvature along arc length: lines, circular arcs and clothoids, and
//! any chain of them.
//!
//! κ(s) is linear on each piece (constant on a line or an arc, a clothoid otherwise), so
//! θ(s) = θ_k + κ_k τ + κ′_k τ²/2 is exact, and x, y are the Fresnel-type integrals of cos θ,
//! sin θ: 5-point Gauss–Legendre on sub-intervals over which θ turns by at most
//! [`MAX_TURN`] rad, accurate to ~1e-13 of the length.

use super::{across_pieces, Path, PathPoint, PathRates, RateBounds};
use crate::error::{coordinate, finite, finite_each, magnitude, Error, Result};
use crate::interval::Interval;
use crate::quadrature::{gauss_legendre, knot_interval};

/// Largest turn of the heading over one quadrature interval \[rad\].
const MAX_TURN: f64 = 0.25;

/// A piece of a curvature path: its length \[m\] and its curvature at each end [1/m], linear in
/// between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Length \[m\] > 0.
    pub length: f64,
    /// κ at the piece's start [1/m].
    pub kappa_start: f64,
    /// κ at its end [1/m].
    pub kappa_end: f64,
}

impl Piece {
    fn slope(&self) -> f64 {
        (self.kappa_end - self.kappa_start) / self.length
    }

    /// The heading turned over the first τ metres \[rad\].
    fn turn(&self, tau: f64) -> f64 {
        self.kappa_start * tau + 0.5 * self.slope() * tau * tau
    }
}

/// A path by arc length s from a start pose, with κ(s) linear on each of its pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvaturePath {
    start: [f64; 3],
    pieces: Vec<Piece>,
    /// Arc length at each piece's start, and the total at the end.
    piece_starts: Vec<f64>,
    /// Arc length and pose (x, y, θ) at each quadrature knot, the piece starts among them.
    knots: Vec<f64>,
    poses: Vec<[f64; 3]>,
}

impl CurvaturePath {
    /// The path from `start` (x, y, θ) through `pieces` (each of finite curvature and length
    /// > 0). The length must stay within 1e100 m.
    pub fn new(start: [f64; 3], pieces: Vec<Piece>) -> Result<Self> {
        coordinate("start[0]", start[0])?;
        coordinate("start[1]", start[1])?;
        finite("start[2]", start[2])?;
        if pieces.is_empty() {
            return Err(Error::invalid("pieces", 0.0, "at least one piece"));
        }
        for (i, p) in pieces.iter().enumerate() {
            magnitude(&format!("pieces[{i}].length"), p.length, "m")?;
            finite_each(&format!("pieces[{i}].kappa"), &[p.kappa_start, p.kappa_end])?;
        }
        let mut piece_starts = vec![0.0];
        let (mut knots, mut poses) = (vec![0.0], vec![start]);
        for piece in &pieces {
            let turn_rate = piece.kappa_start.abs().max(piece.kappa_end.abs());
            let parts = (turn_rate * piece.length / MAX_TURN).ceil().max(1.0);
            if parts > crate::error::MAX_STEPS as f64 {
                return Err(Error::Infeasible(format!(
                    "a piece of length {:?} m at |kappa| up to {turn_rate:?} 1/m winds too many times to tabulate",
                    piece.length
                )));
            }
            let (s0, pose0) = (*knots.last().unwrap_or(&0.0), *poses.last().unwrap_or(&start));
            for k in 1..=parts as usize {
                let at = |k: usize| if k as f64 == parts { piece.length } else { piece.length * k as f64 / parts };
                let (a, b) = (at(k - 1), at(k));
                let previous = *poses.last().unwrap_or(&start);
                let [dx, dy] = displacement(pose0[2], piece, a, b);
                poses.push([previous[0] + dx, previous[1] + dy, pose0[2] + piece.turn(b)]);
                knots.push(s0 + b);
            }
            piece_starts.push(s0 + piece.length);
        }
        let length = *piece_starts.last().unwrap_or(&0.0);
        magnitude("length", length, "m")?;
        Ok(CurvaturePath { start, pieces, piece_starts, knots, poses })
    }

    /// The path of curvature `kappa` [1/m] tabulated at arc lengths `s` \[m\] (non-decreasing
    /// from s\[0\], where the path starts; a repeated s is a jump of κ), linear in between.
    pub fn from_table(start: [f64; 3], s: &[f64], kappa: &[f64]) -> Result<Self> {
        if s.len() < 2 || s.len() != kappa.len() {
            return Err(Error::InvalidInput {
                name: "kappa".into(),
                value: format!("{} values for {} arc lengths", kappa.len(), s.len()),
                allowed: "one curvature per arc length, at least 2".into(),
            });
        }
        finite_each("s", s)?;
        finite_each("kappa", kappa)?;
        let mut pieces = Vec::with_capacity(s.len() - 1);
        for k in 0..s.len() - 1 {
            let length = s[k + 1] - s[k];
            if length < 0.0 {
                return Err(Error::invalid(format!("s[{}]", k + 1), s[k + 1], format!(">= s[{k}]={:?} [m]", s[k])));
            }
            if length > 0.0 {
                pieces.push(Piece { length, kappa_start: kappa[k], kappa_end: kappa[k + 1] });
            }
        }
        if pieces.is_empty() {
            return Err(Error::invalid(format!("s[{}]", s.len() - 1), s[s.len() - 1], "> s[0] (a path of length > 0)"));
        }
        CurvaturePath::new(start, pieces)
    }

    /// A straight line of `length` \[m\] from `start`.
    pub fn line(start: [f64; 3], length: f64) -> Result<Self> {
        CurvaturePath::new(start, vec![Piece { length, kappa_start: 0.0, kappa_end: 0.0 }])
    }

    /// A circular arc of `radius` \[m\] turning by `angle` \[rad\] (> 0 to the left) from `start`.
    pub fn arc(start: [f64; 3], radius: f64, angle: f64) -> Result<Self> {
        magnitude("radius", radius, "m")?;
        if !(angle.is_finite() && angle != 0.0) {
            return Err(Error::invalid("angle", angle, "finite and != 0 [rad]"));
        }
        let kappa = angle.signum() / radius;
        CurvaturePath::new(start, vec![Piece { length: radius * angle.abs(), kappa_start: kappa, kappa_end: kappa }])
    }

    /// A clothoid of `length` \[m\] whose curvature goes linearly from `kappa_start` to
    /// `kappa_end` [1/m].
    pub fn clothoid(start: [f64; 3], length: f64, kappa_start: f64, kappa_end: f64) -> Result<Self> {
        CurvaturePath::new(start, vec![Piece { length, kappa_start, kappa_end }])
    }

    /// This path followed by `next`, which continues from this one's end pose (its own start is
    /// ignored): G¹ continuous, κ may jump at the joint.
    pub fn then(&self, next: &CurvaturePath) -> Result<Self> {
        CurvaturePath::new(self.start, self.pieces.iter().chain(&next.pieces).copied().collect())
    }

    /// The start pose (x, y, θ).
    pub fn start(&self) -> [f64; 3] {
        self.start
    }

    /// The end pose (x, y, θ).
    pub fn end(&self) -> [f64; 3] {
        *self.poses.last().unwrap_or(&self.start)
    }

    /// The pieces.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// The index of the piece holding arc length s.
    fn piece(&self, s: f64) -> usize {
        knot_interval(&self.piece_starts, s)
    }
}

/// ∫ (cos θ, sin θ) ds over [a, b] of a piece whose heading at its start is θ0.
fn displacement(theta0: f64, piece: &Piece, a: f64, b: f64) -> [f64; 2] {
    let heading = |tau: f64| theta0 + piece.turn(tau);
    [gauss_legendre(&|tau| libm::cos(heading(tau)), a, b), gauss_legendre(&|tau| libm::sin(heading(tau)), a, b)]
}

impl Path for CurvaturePath {
    fn domain(&self) -> (f64, f64) {
        (0.0, *self.piece_starts.last().unwrap_or(&0.0))
    }

    fn point(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.domain().1);
        let i = self.piece(s);
        let (piece, s0) = (&self.pieces[i], self.piece_starts[i]);
        let k = knot_interval(&self.knots, s);
        let k = k.max(self.knots.partition_point(|&q| q < s0)); // a knot of this piece
        let theta0 = self.poses[self.knots.partition_point(|&q| q < s0)][2];
        let [dx, dy] = displacement(theta0, piece, self.knots[k] - s0, s - s0);
        let tau = s - s0;
        let theta = theta0 + piece.turn(tau);
        let (sin, cos) = libm::sincos(theta);
        let kappa = piece.kappa_start + piece.slope() * tau;
        PathPoint {
            x: self.poses[k][0] + dx,
            y: self.poses[k][1] + dy,
            theta,
            dz_du: [cos, sin],
            d2z_du2: [-kappa * sin, kappa * cos],
            ds_du: 1.0,
            d2s_du2: 0.0,
            dtheta_du: kappa,
            d2theta_du2: piece.slope(),
        }
    }

    fn rates(&self, s: f64) -> PathRates {
        let s = s.clamp(0.0, self.domain().1);
        let i = self.piece(s);
        let piece = &self.pieces[i];
        let slope = piece.slope();
        let dtheta_du = piece.kappa_start + slope * (s - self.piece_starts[i]);
        PathRates { ds_du: 1.0, d2s_du2: 0.0, dtheta_du, d2theta_du2: slope }
    }

    fn by_arc_length(&self) -> bool {
        true
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.piece_starts[1..self.pieces.len()].to_vec()
    }

    /// κ is linear on a piece: its range is that of its ends.
    fn rate_bounds(&self, u0: f64, u1: f64) -> Option<RateBounds> {
        across_pieces(&self.piece_starts[1..self.pieces.len()], (u0, u1), |a, b| {
            let i = self.piece(0.5 * (a + b));
            let (piece, s0) = (&self.pieces[i], self.piece_starts[i]);
            let kappa = |s: f64| piece.kappa_start + piece.slope() * (s - s0);
            Some(RateBounds {
                ds_du: Interval::point(1.0),
                d2s_du2: Interval::point(0.0),
                dtheta_du: Interval::between(kappa(a), kappa(b)),
                d2theta_du2: Interval::point(piece.slope()),
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_ends_where_the_circle_says() {
        let (r, angle) = (2.0, 2.5);
        let arc = CurvaturePath::arc([1.0, -1.0, 0.3], r, angle).unwrap();
        // Centre to the left of the start heading.
        let centre = [1.0 - r * 0.3f64.sin(), -1.0 + r * 0.3f64.cos()];
        let end = arc.end();
        let expected = [centre[0] + r * (0.3 + angle).sin(), centre[1] - r * (0.3 + angle).cos()];
        assert!((end[0] - expected[0]).abs() < 1e-12 && (end[1] - expected[1]).abs() < 1e-12, "{end:?}");
        assert!((end[2] - (0.3 + angle)).abs() < 1e-15);
        let middle = arc.point(0.5 * r * angle);
        let radius = (middle.x - centre[0]).hypot(middle.y - centre[1]);
        assert!((radius - r).abs() < 1e-12 && (middle.dtheta_du - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_table_with_a_repeated_arc_length_jumps_in_curvature() {
        let path = CurvaturePath::from_table([0.0; 3], &[0.0, 1.0, 1.0, 3.0], &[0.0, 0.0, 0.5, 0.5]).unwrap();
        assert_eq!(path.pieces().len(), 2);
        assert_eq!(path.breakpoints(), vec![1.0]);
        assert_eq!(path.rates(0.999).dtheta_du, 0.0);
        assert_eq!(path.rates(1.001).dtheta_du, 0.5);
        let line_then_arc =
            CurvaturePath::line([0.0; 3], 1.0).unwrap().then(&CurvaturePath::arc([9.0; 3], 2.0, 1.0).unwrap()).unwrap();
        let (a, b) = (path.end(), line_then_arc.end());
        assert!(a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-12), "{a:?} vs {b:?}");
    }

    #[test]
    fn bad_tables_are_refused_by_name() {
        let error = |s: &[f64], k: &[f64]| CurvaturePath::from_table([0.0; 3], s, k).unwrap_err().to_string();
        assert_eq!(
            error(&[0.0, 1.0], &[0.0]),
            "kappa=1 values for 2 arc lengths must be one curvature per arc length, at least 2"
        );
        assert_eq!(error(&[0.0, 2.0, 1.0], &[0.0; 3]), "s[2]=1.0 must be >= s[1]=2.0 [m]");
        assert_eq!(error(&[0.0, f64::NAN], &[0.0; 2]), "s[1]=NaN must be finite");
        assert_eq!(error(&[1.0, 1.0], &[0.0; 2]), "s[1]=1.0 must be > s[0] (a path of length > 0)");
    }
}
