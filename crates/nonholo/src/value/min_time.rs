//! The minimum time to a goal by dynamic programming: semi-Lagrangian value iteration on a
//! grid over (x, y, θ), θ periodic (Falcone and Ferretti, "Semi-Lagrangian Approximation
//! Schemes for Linear and Hamilton–Jacobi Equations", SIAM, 2014, ch. 8).
//!
//! T(x) = min over the controls u of [τ + T(x ⊕ τu)], where x ⊕ τu is the unicycle's exact
//! motion under u held for τ, T interpolated multilinearly there; T = 0 in the goal, +∞ in an
//! obstacle and off the grid. The controls are [`Unicycle::extreme_controls`]. A step that ends
//! in the goal is charged the fraction of τ at which the
//! straight chord crosses the goal's boundary.
//!
//! The iteration runs on Kružkov's transform of the time, v = 1 − exp(−T/s) (Falcone and
//! Ferretti, §8.1), which maps +∞ to 1: v(x) = min over u of [1 − β + β v(x ⊕ τu)], β =
//! exp(−τ/s), v = 1 in obstacles and off the grid (a path may not leave the box). Interpolation
//! mixes a point's v with its neighbours', and the transform keeps what a neighbour that
//! cannot reach the goal adds bounded: a share p of such a neighbour adds about s·p to T, where
//! a large finite stand-in for +∞ in T would add p times that stand-in. The scale s is a tenth
//! of the time to drive half the box's perimeter and turn once; a time beyond thirty of it
//! (where 1 − v nears the rounding of f64) is +∞.

use std::f64::consts::TAU;

use rayon::prelude::*;

use super::grid::StateGrid;
use super::level_set::Unicycle;
use crate::error::{count_in, positive, Error, Result};
use crate::model::unicycle_step_exact;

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
    let controls = dynamics.extreme_controls();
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
    let scale = ((grid.hi()[0] - grid.lo()[0] + grid.hi()[1] - grid.lo()[1]) / top + TAU / dynamics.omega_max) / 10.0;
    let beta = (-tau / scale).exp();
    // v at T = 30 s (thirty scales): a time beyond it is +∞.
    let limit = 1.0 - (-30.0f64).exp();
    let mut times: Vec<f64> = (0..len).map(|i| if goal[i] <= 0.0 && !blocked(i) { 0.0 } else { 1.0 }).collect();
    let mut next = times.clone();
    let (sx, sy) = (n[1] * n[2], n[2]);
    let interpolate = |field: &[f64], i: usize, j: usize, foot: &Foot| -> f64 {
        let (x, y) = (i as isize + foot.offset[0], j as isize + foot.offset[1]);
        let f = foot.fraction;
        let inside = |a: isize, m: usize, frac: f64| a >= 0 && (a as usize + usize::from(frac > 0.0)) < m;
        if !inside(x, n[0], f[0]) || !inside(y, n[1], f[1]) {
            return 1.0;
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
                    if current[index] == 0.0 || blocked(index) {
                        continue;
                    }
                    let (j, k) = (local / sy, local % sy);
                    let near_goal = goal[index] < reach;
                    let mut best = current[index];
                    for foot in &feet[k] {
                        let mut candidate = 1.0 - beta + beta * interpolate(current, i, j, foot);
                        if near_goal {
                            let there = interpolate(goal, i, j, foot);
                            if there < 0.0 {
                                let crossed = tau * goal[index] / (goal[index] - there);
                                candidate = candidate.min(-(-crossed / scale).exp_m1());
                            }
                        }
                        best = best.min(candidate);
                    }
                    if best < *t {
                        // The change of T = −s ln(1 − v), where it is finite (from +∞: +∞).
                        if best < limit {
                            let was_finite = *t < limit;
                            change = change.max(if was_finite {
                                scale * ((1.0 - *t) / (1.0 - best)).ln()
                            } else {
                                f64::INFINITY
                            });
                        }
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
    times.iter_mut().for_each(|v| *v = if *v < limit { -scale * (-*v).ln_1p() } else { f64::INFINITY });
    Ok(Solved { times, sweeps, step: tau, residual })
}
