//! Smoothing of a grid path: shortcut it by line of sight, run a C² cubic spline through the
//! remaining waypoints (by chord length, clamped to the start and goal headings), and check
//! the spline against the inflated map; where it would hit an obstacle, put back the grid
//! path's points of that stretch (smooth less) and check again. A colliding path is never
//! returned.

use super::astar::GridPath;
use super::grid::OccupancyGrid;
use crate::error::{count_in, Error, Result};
use crate::path::{curve_heading, curve_point, curve_rates, HeadingTable, Path, PathPoint, PathRates};
use crate::quadrature::uniform_knots;

/// A C² cubic spline through waypoints, parameterized by chord length u \[m\], with the
/// tangent at each end given by a heading (a clamped spline).
#[derive(Debug, Clone, PartialEq)]
pub struct SplinePath {
    knots: Vec<f64>,
    points: Vec<[f64; 2]>,
    /// Second derivatives at the knots.
    curvature: Vec<[f64; 2]>,
    heading: HeadingTable,
}

impl SplinePath {
    /// The clamped spline through `points` (≥ 2, consecutive ones distinct) leaving along
    /// `start_heading` and arriving along `goal_heading` \[rad\].
    pub fn new(points: Vec<[f64; 2]>, start_heading: f64, goal_heading: f64) -> Result<Self> {
        count_in("points", points.len(), 2.., "waypoints")?;
        let mut knots = vec![0.0];
        for w in points.windows(2) {
            let chord = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            if chord.is_nan() || chord <= 0.0 {
                return Err(Error::Infeasible(format!(
                    "two consecutive waypoints coincide at ({:?}, {:?})",
                    w[0][0], w[0][1]
                )));
            }
            knots.push(knots.last().copied().unwrap_or(0.0) + chord);
        }
        let ends = [[start_heading.cos(), start_heading.sin()], [goal_heading.cos(), goal_heading.sin()]];
        let mut curvature = vec![[0.0; 2]; points.len()];
        for axis in 0..2 {
            let values: Vec<f64> = points.iter().map(|p| p[axis]).collect();
            let m = clamped_second_derivatives(&knots, &values, ends[0][axis], ends[1][axis]);
            for (c, v) in curvature.iter_mut().zip(m) {
                c[axis] = v;
            }
        }
        let mut path = SplinePath {
            knots,
            points,
            curvature,
            heading: HeadingTable::new((0.0, 1.0), start_heading, &|_| start_heading, 0.0)
                .expect("a constant heading needs 128 intervals"),
        };
        path.heading = curve_heading(&|u| path.derivatives(u), path.domain(), start_heading, 64 * path.points.len())
            .ok_or_else(|| Error::Infeasible("the spline through the waypoints stops or turns in place".into()))?;
        Ok(path)
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// S, S′, S″, S‴ at u.
    #[allow(clippy::needless_range_loop)] // one index runs over x and y of four arrays
    fn derivatives(&self, u: f64) -> [[f64; 2]; 4] {
        let n = self.knots.len() - 1;
        let u = u.clamp(0.0, self.knots[n]);
        let i = self.knots.partition_point(|&k| k <= u).clamp(1, n) - 1;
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
}

/// Second derivatives of the clamped cubic spline through (knots, values) with end slopes
/// d0, d1: the tridiagonal system solved by the Thomas algorithm.
fn clamped_second_derivatives(knots: &[f64], values: &[f64], d0: f64, d1: f64) -> Vec<f64> {
    let n = knots.len();
    let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|i| (values[i + 1] - values[i]) / h[i]).collect();
    let (mut sub, mut diag, mut sup, mut rhs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    diag[0] = 2.0 * h[0];
    sup[0] = h[0];
    rhs[0] = 6.0 * (slope[0] - d0);
    for i in 1..n - 1 {
        sub[i] = h[i - 1];
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        sup[i] = h[i];
        rhs[i] = 6.0 * (slope[i] - slope[i - 1]);
    }
    sub[n - 1] = h[n - 2];
    diag[n - 1] = 2.0 * h[n - 2];
    rhs[n - 1] = 6.0 * (d1 - slope[n - 2]);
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
}

/// Whether the straight segment a→b stays in free cells (sampled every quarter cell).
fn line_of_sight(grid: &OccupancyGrid, a: [f64; 2], b: [f64; 2]) -> bool {
    let steps = ((a[0] - b[0]).hypot(a[1] - b[1]) / (0.25 * grid.resolution())).ceil().max(1.0) as usize;
    (0..=steps).all(|k| {
        let w = k as f64 / steps as f64;
        grid.is_free_at(a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]))
    })
}

/// The u of the first sample of `path` on `(u0, u1)` (every quarter cell) in a blocked cell,
/// if any.
pub(crate) fn first_collision(grid: &OccupancyGrid, path: &SplinePath, (u0, u1): (f64, f64)) -> Option<f64> {
    let steps = ((u1 - u0) / (0.25 * grid.resolution())).ceil().max(1.0) as usize;
    uniform_knots((u0, u1), steps).find(|&u| {
        let p = path.derivatives(u)[0];
        !grid.is_free_at(p[0], p[1])
    })
}

/// Smooths `grid_path` (from A* on the inflated `grid`) from the pose `start` to the pose
/// `goal` (x, y, θ) into a spline that stays in free cells of `grid`.
pub fn smooth_path(grid: &OccupancyGrid, grid_path: &GridPath, start: [f64; 3], goal: [f64; 3]) -> Result<SplinePath> {
    // Dense waypoints: the exact start, the interior cell centres, the exact goal.
    let n = grid_path.cells.len();
    let mut dense = vec![[start[0], start[1]]];
    dense.extend(grid_path.cells.iter().take(n.saturating_sub(1)).skip(1).map(|&c| grid.centre_of(c)));
    dense.push([goal[0], goal[1]]);
    dense.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9);
    if dense.len() < 2 {
        return Err(Error::Infeasible("the start is at the goal: there is no path to smooth".into()));
    }
    // Shortcut: keep the farthest visible waypoint from each kept one.
    let mut keep = vec![0];
    while *keep.last().unwrap_or(&0) < dense.len() - 1 {
        let i = *keep.last().unwrap_or(&0);
        let j = (i + 1..dense.len()).rev().find(|&j| line_of_sight(grid, dense[i], dense[j])).unwrap_or(i + 1);
        keep.push(j);
    }
    loop {
        let points: Vec<[f64; 2]> = keep.iter().map(|&i| dense[i]).collect();
        let spline = SplinePath::new(points, start[2], goal[2])?;
        let Some(u) = first_collision(grid, &spline, spline.domain()) else { return Ok(spline) };
        // Smooth less where it hits: put back the dense waypoint halfway along that stretch.
        let stretch = spline.knots.partition_point(|&k| k <= u).clamp(1, keep.len() - 1) - 1;
        let (a, b) = (keep[stretch], keep[stretch + 1]);
        if b - a < 2 {
            return Err(Error::Infeasible(format!(
                "no smooth path clears the obstacles near ({:.3}, {:.3}): the spline through every grid cell still collides",
                spline.derivatives(u)[0][0],
                spline.derivatives(u)[0][1]
            )));
        }
        keep.insert(stretch + 1, (a + b) / 2);
    }
}
