//! The minimum time to a goal by dynamic programming: semi-Lagrangian value iteration on a
//! grid over (x, y, θ), θ periodic (Falcone and Ferretti, "Semi-Lagrangian Approximation
//! Schemes for Linear and Hamilton–Jacobi Equations", SIAM, 2014, ch. 8).
//!
//! T(x) = min over the controls u of [τ + T(x ⊕ τu)], where x ⊕ τu is the unicycle's exact
//! motion under u held for τ, T interpolated multilinearly there; T = 0 in the goal, +∞ in an
//! obstacle and off the grid. The controls are V at the ends of the speed interval (and 0 where
//! it holds 0) with ω ∈ {−omega_max, 0, omega_max}: the Hamiltonian is linear in u, so these
//! attain its minimum. A step that ends in the goal is charged the fraction of τ at which the
//! straight chord crosses the goal's boundary.
//!
//! The iteration starts from [`UNSOLVED`] (not +∞) away from the goal, so that a foot between a
//! solved point and an unsolved one gives a large finite time that later sweeps lower. A time
//! still beyond ten times that of driving around the grid's box and turning once is +∞ at the
//! end: the goal cannot be reached from there (on the grid's resolution).

use std::f64::consts::TAU;

use rayon::prelude::*;

use super::grid::StateGrid;
use super::level_set::Unicycle;
use crate::error::{count_in, positive, Error, Result};
use crate::model::unicycle_step_exact;

/// The time of a point not yet solved \[s\].
pub const UNSOLVED: f64 = 1e9;

/// How the iteration runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// τ \[s\]; None: the time to cross the larger of the x and y spacings at the top speed.
    pub step: Option<f64>,
    /// It stops when no point's time changes by more than this \[s\].
    pub tolerance: f64,
    /// The most sweeps.
    pub max_sweeps: usize,
}

impl Default for Iteration {
    fn default() -> Self {
        Iteration { step: None, tolerance: 1e-6, max_sweeps: 10_000 }
    }
}

/// A solved minimum-time value: the times \[s\] at the grid's points (+∞ where the goal cannot
/// be reached), and how the iteration went.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    /// T at the grid's points, C order.
    pub times: Vec<f64>,
    /// The sweeps run.
    pub sweeps: usize,
    /// τ \[s\].
    pub step: f64,
    /// The largest change of the last sweep \[s\].
    pub residual: f64,
}

/// Where a control's step from a point at heading index k lands, relative to the point: the
/// lower corner's offsets along x, y, θ and the fractions toward the upper one.
#[derive(Debug, Clone, Copy)]
struct Foot {
    offset: [isize; 3],
    fraction: [f64; 3],
}

/// Solves the minimum time to where `goal` ≤ 0, never entering where `obstacle` ≤ 0 (signed
/// distances at the grid's points); `progress(sweep, max_sweeps)` after each sweep.
pub fn solve(
    grid: &StateGrid,
    dynamics: &Unicycle,
    goal: &[f64],
    obstacle: Option<&[f64]>,
    iteration: &Iteration,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Solved> {
    if grid.ndim() != 3 || grid.periodic() != [false, false, true] {
        return Err(Error::InvalidInput {
            name: "grid".into(),
            value: format!("{} axes, periodic {:?}", grid.ndim(), grid.periodic()),
            allowed: "three axes (x, y, θ), θ periodic".into(),
        });
    }
    dynamics.validate()?;
    positive("tolerance", iteration.tolerance, "s")?;
    count_in("max_sweeps", iteration.max_sweeps, 1..=1_000_000, "sweeps")?;
    let top = dynamics.speed[0].abs().max(dynamics.speed[1].abs());
    if top == 0.0 {
        return Err(Error::invalid("speed", 0.0, "an interval with a non-zero end [m/s]"));
    }
    let h = [grid.spacing(0), grid.spacing(1), grid.spacing(2)];
    let tau = match iteration.step {
        Some(step) => positive("step", step, "s")?,
        None => h[0].max(h[1]) / top,
    };
    let n = [grid.shape()[0], grid.shape()[1], grid.shape()[2]];
    let mut speeds = vec![dynamics.speed[0]];
    if dynamics.speed[1] != dynamics.speed[0] {
        speeds.push(dynamics.speed[1]);
    }
    if dynamics.speed[0] < 0.0 && dynamics.speed[1] > 0.0 {
        speeds.push(0.0);
    }
    let controls: Vec<[f64; 2]> = speeds
        .iter()
        .flat_map(|&v| [-dynamics.omega_max, 0.0, dynamics.omega_max].map(|w| [v, w]))
        .filter(|u| *u != [0.0, 0.0])
        .collect();
    // The feet of each control from each heading: the same at every (x, y).
    let feet: Vec<Vec<Foot>> = (0..n[2])
        .map(|k| {
            let theta = grid.coordinate(2, k);
            controls
                .iter()
                .map(|&u| {
                    let end = unicycle_step_exact(&[0.0, 0.0, theta], u, tau);
                    let shift = [end[0] / h[0], end[1] / h[1], (end[2] - grid.lo()[2]) / h[2]];
                    let below = shift.map(f64::floor);
                    Foot {
                        offset: [below[0] as isize, below[1] as isize, below[2] as isize],
                        fraction: [shift[0] - below[0], shift[1] - below[1], shift[2] - below[2]],
                    }
                })
                .collect()
        })
        .collect();
    let len = grid.len();
    for (name, values) in [("goal", Some(goal)), ("obstacle", obstacle)] {
        if let Some(values) = values.filter(|v| v.len() != len) {
            return Err(Error::InvalidInput {
                name: name.into(),
                value: format!("{} values", values.len()),
                allowed: format!("one per grid point ({len})"),
            });
        }
    }
    let blocked = |i: usize| obstacle.is_some_and(|o| o[i] <= 0.0);
    let mut times: Vec<f64> = (0..len)
        .map(|i| {
            if goal[i] <= 0.0 && !blocked(i) {
                0.0
            } else if blocked(i) {
                f64::INFINITY
            } else {
                UNSOLVED
            }
        })
        .collect();
    let mut next = times.clone();
    let (sx, sy) = (n[1] * n[2], n[2]);
    let interpolate = |field: &[f64], i: usize, j: usize, foot: &Foot| -> f64 {
        let (x, y) = (i as isize + foot.offset[0], j as isize + foot.offset[1]);
        let f = foot.fraction;
        let inside = |a: isize, m: usize, frac: f64| a >= 0 && (a as usize + usize::from(frac > 0.0)) < m;
        if !inside(x, n[0], f[0]) || !inside(y, n[1], f[1]) {
            return f64::INFINITY;
        }
        let k0 = foot.offset[2].rem_euclid(n[2] as isize) as usize;
        let k1 = (k0 + 1) % n[2];
        let mut total = 0.0;
        for (dx, wx) in [(0, 1.0 - f[0]), (1, f[0])] {
            for (dy, wy) in [(0, 1.0 - f[1]), (1, f[1])] {
                for (k, wt) in [(k0, 1.0 - f[2]), (k1, f[2])] {
                    let w = wx * wy * wt;
                    if w > 0.0 {
                        total += w * field[(x as usize + dx) * sx + (y as usize + dy) * sy + k];
                    }
                }
            }
        }
        total
    };
    let reach = top * tau * 1.01;
    let mut residual = f64::INFINITY;
    let mut sweeps = 0;
    while sweeps < iteration.max_sweeps && residual > iteration.tolerance {
        let current = &times;
        residual = next
            .par_chunks_mut(sx)
            .enumerate()
            .map(|(i, slab)| {
                let mut change: f64 = 0.0;
                for (local, t) in slab.iter_mut().enumerate() {
                    let index = i * sx + local;
                    if current[index] == 0.0 || current[index] == f64::INFINITY {
                        continue;
                    }
                    let (j, k) = (local / sy, local % sy);
                    let near_goal = goal[index] < reach;
                    let mut best = current[index];
                    for foot in &feet[k] {
                        let mut candidate = tau + interpolate(current, i, j, foot);
                        if near_goal {
                            let there = interpolate(goal, i, j, foot);
                            if there < 0.0 {
                                candidate = candidate.min(tau * goal[index] / (goal[index] - there));
                            }
                        }
                        best = best.min(candidate);
                    }
                    if best < *t {
                        change = change.max(*t - best);
                        *t = best;
                    }
                }
                change
            })
            .reduce(|| 0.0, f64::max);
        times.copy_from_slice(&next);
        sweeps += 1;
        progress(sweeps, iteration.max_sweeps);
    }
    // Beyond ten times the longest sensible time, a time is the trace of an unsolved corner.
    let unreachable =
        10.0 * (2.0 * (grid.hi()[0] - grid.lo()[0] + grid.hi()[1] - grid.lo()[1]) / top + TAU / dynamics.omega_max);
    times.iter_mut().filter(|t| **t >= unreachable).for_each(|t| *t = f64::INFINITY);
    Ok(Solved { times, sweeps, step: tau, residual })
}
