//! Hamilton–Jacobi reachability by level sets: the backward reachable tube of the unicycle on a
//! grid over (x, y, θ), θ periodic.
//!
//! The value solves ∂V/∂t + min(0, H(x, ∇V)) = 0 backward from V(x, 0) = l(x) (Mitchell,
//! Bayen and Tomlin, "A time-dependent Hamilton–Jacobi formulation of reachable sets for
//! continuous dynamic games", IEEE TAC 50(7), 2005), with H(x, p) = min over the controls (to
//! reach) or max (to avoid) of p·f(x, u), the input disturbance playing against the control.
//! Obstacles of a reach-avoid problem enter as V ← max(V, g) after each step (Fisac et al.,
//! "Reach-avoid problems with time-varying dynamics, targets and constraints", HSCC 2015).
//!
//! The scheme is hj_reachability's "very high" accuracy: WENO5 one-sided derivatives
//! ([`super::weno`]), a Lax–Friedrichs numerical Hamiltonian with the dissipation the dynamics'
//! bounds give at each state (global over ∇V), third-order TVD Runge–Kutta at a CFL step,
//! ghost cells extrapolated away from zero along x and y and periodic along θ.

use rayon::prelude::*;

use super::grid::StateGrid;
use super::weno::{self, Real, LANES};
use crate::error::{finite, non_negative, positive, Error, Result};
use crate::robot::Robot;

/// Cells of padding on each side of an axis (the WENO5 stencil's half-width).
const GHOST: usize = 3;

/// Whether the control drives the value down (to reach a target) or up (to stay away from an
/// obstacle).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// min over the controls of ∇V·f: the set from which the target can be reached.
    Reach,
    /// max over the controls of ∇V·f: the set from which the obstacle can be avoided.
    Avoid,
}

impl Objective {
    /// −1 where the control minimizes ∇V·f, +1 where it maximizes it.
    pub fn sign(self) -> f64 {
        match self {
            Objective::Reach => -1.0,
            Objective::Avoid => 1.0,
        }
    }
}

/// The unicycle ẋ = V cos θ, ẏ = V sin θ, θ̇ = ω with V ∈ `speed` = [v_lo, v_hi] \[m/s\],
/// |ω| ≤ `omega_max` \[rad/s\], and a disturbance on each input bounded by `disturbance`
/// (δV \[m/s\], δω \[rad/s\]) that plays against the control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    /// The interval V may take \[m/s\]: a Dubins car is (1, 1), a car with reverse (−1, 1).
    pub speed: [f64; 2],
    /// The bound on |ω| \[rad/s\].
    pub omega_max: f64,
    /// Bounds on the input disturbances (δV \[m/s\], δω \[rad/s\]).
    pub disturbance: [f64; 2],
}

impl Unicycle {
    /// The unicycle of `robot`: V in `speed` (default ±v_max), which must lie within ±v_max,
    /// |ω| ≤ the robot's omega_max, and the input disturbance bounded by `disturbance`.
    pub fn of_robot(robot: &Robot, speed: Option<[f64; 2]>, disturbance: [f64; 2]) -> Result<Self> {
        robot.validate()?;
        let speed = speed.unwrap_or([-robot.v_max, robot.v_max]);
        for (i, v) in speed.into_iter().enumerate() {
            finite(&format!("speed[{i}]"), v)?;
            if v.abs() > robot.v_max {
                return Err(Error::invalid(format!("speed[{i}]"), v, format!("within ±v_max={:?} [m/s]", robot.v_max)));
            }
        }
        let dynamics = Unicycle { speed, omega_max: robot.omega_max, disturbance };
        dynamics.validate()?;
        Ok(dynamics)
    }

    /// Checks the bounds.
    pub fn validate(&self) -> Result<()> {
        finite("speed[0]", self.speed[0])?;
        finite("speed[1]", self.speed[1])?;
        if self.speed[1] < self.speed[0] {
            return Err(Error::invalid("speed[1]", self.speed[1], format!(">= speed[0]={:?} [m/s]", self.speed[0])));
        }
        positive("omega_max", self.omega_max, "rad/s")?;
        non_negative("disturbance[0]", self.disturbance[0], "m/s")?;
        non_negative("disturbance[1]", self.disturbance[1], "rad/s")?;
        Ok(())
    }

    /// The controls at the corners of the input box: V at the ends of `speed` (and 0 where the
    /// interval holds it), ω at −omega_max, 0 and omega_max, without (0, 0). The Hamiltonian is
    /// linear in the control, so these attain its extremes.
    pub fn extreme_controls(&self) -> Vec<[f64; 2]> {
        let mut speeds = vec![self.speed[0]];
        if self.speed[1] != self.speed[0] {
            speeds.push(self.speed[1]);
        }
        if self.speed[0] < 0.0 && self.speed[1] > 0.0 {
            speeds.push(0.0);
        }
        speeds
            .iter()
            .flat_map(|&v| [-self.omega_max, 0.0, self.omega_max].map(|w| [v, w]))
            .filter(|u| *u != [0.0, 0.0])
            .collect()
    }

    /// The largest |∂H/∂p| along each axis at heading sincos: the Lax–Friedrichs dissipation.
    pub fn dissipation(&self, (sin, cos): (f64, f64)) -> [f64; 3] {
        let v = self.speed[0].abs().max(self.speed[1].abs()) + self.disturbance[0];
        [cos.abs() * v, sin.abs() * v, self.omega_max + self.disturbance[1]]
    }

    /// The control that attains the Hamiltonian's min (reach, `sign` −1) or max (avoid, +1)
    /// for the gradient p at heading sincos: (V, ω), bang-bang; ω = 0 where p_θ = 0.
    pub fn optimal_control(&self, sign: f64, (sin, cos): (f64, f64), p: [f64; 3]) -> [f64; 2] {
        let pv = sign * (p[0] * cos + p[1] * sin);
        let v = if pv > 0.0 {
            self.speed[1]
        } else if pv < 0.0 {
            self.speed[0]
        } else {
            0.0f64.clamp(self.speed[0], self.speed[1])
        };
        let w = sign * p[2];
        [
            v,
            if w > 0.0 {
                self.omega_max
            } else if w < 0.0 {
                -self.omega_max
            } else {
                0.0
            },
        ]
    }
}

/// A backward reachable tube to solve.
#[derive(Debug, Clone, Copy)]
pub struct Tube<'a> {
    /// The dynamics.
    pub dynamics: Unicycle,
    /// Reach or avoid.
    pub objective: Objective,
    /// l(x) at the grid's points (C order): negative inside the target (reach), or positive
    /// away from the obstacle (avoid).
    pub initial: &'a [f64],
    /// g(x), positive inside the obstacles of a reach-avoid problem: V ← max(V, g) after each
    /// step.
    pub obstacle: Option<&'a [f64]>,
    /// The horizon \[s\].
    pub horizon: f64,
    /// The Courant number of the step (hj_reachability's default is 0.75).
    pub cfl: f64,
}

/// A solved tube: its values at the grid's points and how the solve went.
#[derive(Debug, Clone, PartialEq)]
pub struct TubeSolution {
    /// V(x, −horizon) at the grid's points, C order.
    pub values: Vec<f64>,
    /// The Runge–Kutta steps taken.
    pub steps: usize,
    /// The CFL step \[s\] (the last step may be shorter).
    pub time_step: f64,
    /// The first horizon \[s\] at which V(x) ≤ 0, linear in time within a step; +∞ where V
    /// stays positive over the whole horizon. For a reach(-avoid) tube this is the minimum time
    /// to the target (Mitchell's time-to-reach).
    pub arrival: Vec<f64>,
}

/// The index layout of the padded values: GHOST cells on each side of each axis.
#[derive(Debug, Clone, Copy)]
struct Padded {
    n: [usize; 3],
    /// Strides of x and y in the padded array (θ's is 1).
    sx: usize,
    sy: usize,
}

impl Padded {
    fn new(n: [usize; 3]) -> Self {
        let sy = n[2] + 2 * GHOST;
        Padded { n, sx: (n[1] + 2 * GHOST) * sy, sy }
    }

    /// The padded length, with a block of slack at the end for the last row's last block.
    fn len(&self) -> usize {
        (self.n[0] + 2 * GHOST) * self.sx + LANES
    }

    fn at(&self, i: usize, j: usize, k: usize) -> usize {
        (i + GHOST) * self.sx + (j + GHOST) * self.sy + k + GHOST
    }

    fn pad(&self, values: &[f64], out: &mut [Real]) {
        let [nx, ny, nt] = self.n;
        for i in 0..nx {
            for j in 0..ny {
                let from = (i * ny + j) * nt;
                let to = self.at(i, j, 0);
                out[to..to + nt].iter_mut().zip(&values[from..from + nt]).for_each(|(o, &v)| *o = v as Real);
            }
        }
    }

    fn unpad<T: Copy + Into<f64>>(&self, padded: &[T]) -> Vec<f64> {
        let [nx, ny, nt] = self.n;
        let mut out = Vec::with_capacity(nx * ny * nt);
        for i in 0..nx {
            for j in 0..ny {
                let at = self.at(i, j, 0);
                out.extend(padded[at..at + nt].iter().map(|&v| v.into()));
            }
        }
        out
    }

    /// Fills the ghost cells: periodic along θ; along x and y extrapolated from the edge's
    /// slope, away from zero (so that a level set does not enter through the grid's boundary).
    fn fill_ghosts(&self, u: &mut [Real]) {
        let [nx, ny, nt] = self.n;
        for i in 0..nx {
            for j in 0..ny {
                let at = self.at(i, j, 0);
                for m in 1..=GHOST {
                    u[at - m] = u[at + nt - m];
                    u[at + nt - 1 + m] = u[at + m - 1];
                }
            }
        }
        let extrapolate = |u: &mut [Real], edge: usize, inner: usize, outward: isize, stride: usize| {
            let (v, slope) = (u[edge], (u[edge] - u[inner]).abs());
            let sign = if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            };
            for m in 1..=GHOST {
                u[(edge as isize + outward * (m * stride) as isize) as usize] = v + sign * slope * m as Real;
            }
        };
        for j in 0..ny {
            for k in 0..nt {
                extrapolate(u, self.at(0, j, k), self.at(1, j, k), -1, self.sx);
                extrapolate(u, self.at(nx - 1, j, k), self.at(nx - 2, j, k), 1, self.sx);
            }
        }
        for i in 0..nx {
            for k in 0..nt {
                extrapolate(u, self.at(i, 0, k), self.at(i, 1, k), -1, self.sy);
                extrapolate(u, self.at(i, ny - 1, k), self.at(i, ny - 2, k), 1, self.sy);
            }
        }
    }
}

/// The per-heading constants of a step, one array per constant (a loop over the headings
/// vectorizes over arrays of numbers).
struct Headings {
    sin: Vec<Real>,
    cos: Vec<Real>,
    /// The Lax–Friedrichs dissipation along x and y (along θ it is the same at every heading).
    alpha_x: Vec<Real>,
    alpha_y: Vec<Real>,
    alpha_theta: Real,
}

/// What a stage computes: out = a·base + b·(u + dt·min(0, Ĥ(u))) at the interior points.
#[derive(Clone, Copy)]
struct Stage {
    a: Real,
    b: Real,
    dt: Real,
}

/// The Hamiltonian's coefficients: σ = −1 to reach, +1 to avoid; V ∈ [lo, hi]; the turn rate
/// the control keeps against the disturbance, ω_max − δω; the speed disturbance δV.
#[derive(Clone, Copy)]
struct Coefficients {
    sign: Real,
    lo: Real,
    hi: Real,
    turn: Real,
    speed_disturbance: Real,
}

impl Coefficients {
    /// H at heading (sin θ, cos θ) for the gradient p = (pₓ, p_y, p_θ): σ·(max(σ lo p_V, σ hi
    /// p_V) + turn·|p_θ| − δV·|p_V|), with p_V = pₓ cos θ + p_y sin θ.
    #[inline(always)]
    fn hamiltonian(&self, sin: Real, cos: Real, p: [Real; 3]) -> Real {
        let pv = p[0] * cos + p[1] * sin;
        let best = (self.sign * self.lo * pv).max(self.sign * self.hi * pv);
        self.sign * (best + self.turn * p[2].abs() - self.speed_disturbance * pv.abs())
    }
}

/// What every row of a step shares.
struct Step<'a> {
    layout: Padded,
    inverse: [Real; 3],
    coefficients: Coefficients,
    headings: &'a Headings,
}

impl Step<'_> {
    /// One row of the stage: the points along θ from the padded index `c0`, into `out`, LANES
    /// at a time (the last block computes past the row's end into the padding, and keeps only
    /// the row's points).
    #[inline(always)]
    fn row(&self, u: &[Real], base: &[Real], out: &mut [Real], c0: usize, stage: Stage) {
        let nt = self.layout.n[2];
        let (sx, sy) = (self.layout.sx, self.layout.sy);
        let h = self.headings;
        let Stage { a, b, dt } = stage;
        let block = |values: &[Real], at: usize| -> [Real; LANES] {
            *values[at..].first_chunk().expect("the padding holds a block")
        };
        for k0 in (0..nt).step_by(LANES) {
            let c = c0 + k0;
            let stencil = |stride: usize| -> [[Real; LANES]; 7] {
                std::array::from_fn(|m| block(u, c + m * stride - GHOST * stride))
            };
            let (lx, rx) = weno::derivatives_lanes(&stencil(sx), self.inverse[0]);
            let (ly, ry) = weno::derivatives_lanes(&stencil(sy), self.inverse[1]);
            let (lt, rt) = weno::derivatives_lanes(&stencil(1), self.inverse[2]);
            let (sin, cos) = (&h.sin[k0..][..LANES], &h.cos[k0..][..LANES]);
            let (ax, ay) = (&h.alpha_x[k0..][..LANES], &h.alpha_y[k0..][..LANES]);
            let (centre, base) = (block(u, c), block(base, c));
            let mut next = [0.0; LANES];
            for l in 0..LANES {
                let p = [0.5 * (lx[l] + rx[l]), 0.5 * (ly[l] + ry[l]), 0.5 * (lt[l] + rt[l])];
                let hamiltonian = self.coefficients.hamiltonian(sin[l], cos[l], p)
                    + 0.5 * (ax[l] * (rx[l] - lx[l]) + ay[l] * (ry[l] - ly[l]) + h.alpha_theta * (rt[l] - lt[l]));
                next[l] = a * base[l] + b * (centre[l] + dt * hamiltonian.min(0.0));
            }
            let kept = LANES.min(nt - k0);
            out[k0..k0 + kept].copy_from_slice(&next[..kept]);
        }
    }

    /// The rows of one slab (a fixed interior x index) of the stage.
    fn slab(&self, u: &[Real], base: &[Real], out: &mut [Real], slab: usize, stage: Stage) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has the feature the function is compiled for.
            return unsafe { self.slab_avx2(u, base, out, slab, stage) };
        }
        self.slab_portable(u, base, out, slab, stage)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn slab_avx2(&self, u: &[Real], base: &[Real], out: &mut [Real], slab: usize, stage: Stage) {
        self.slab_portable(u, base, out, slab, stage)
    }

    #[inline(always)]
    fn slab_portable(&self, u: &[Real], base: &[Real], out: &mut [Real], slab: usize, stage: Stage) {
        let layout = self.layout;
        for j in 0..layout.n[1] {
            let c0 = layout.at(slab - GHOST, j, 0);
            let local = c0 - slab * layout.sx;
            self.row(u, base, &mut out[local..], c0, stage);
        }
    }

    /// The stage at every interior point, the slabs in parallel.
    fn run(&self, u: &[Real], base: &[Real], out: &mut [Real], stage: Stage) {
        let interior = GHOST..GHOST + self.layout.n[0];
        out.par_chunks_mut(self.layout.sx)
            .enumerate()
            .filter(|(slab, _)| interior.contains(slab))
            .for_each(|(slab, out)| self.slab(u, base, out, slab, stage));
    }
}

/// Solves `tube` on `grid` (three axes, x, y, θ, θ periodic); `progress(step, steps)` is called
/// after each step.
pub fn solve(grid: &StateGrid, tube: &Tube, progress: &mut dyn FnMut(usize, usize)) -> Result<TubeSolution> {
    if grid.ndim() != 3 || grid.periodic() != [false, false, true] {
        return Err(Error::InvalidInput {
            name: "grid".into(),
            value: format!("{} axes, periodic {:?}", grid.ndim(), grid.periodic()),
            allowed: "three axes (x, y, θ), θ periodic".into(),
        });
    }
    tube.dynamics.validate()?;
    positive("horizon", tube.horizon, "s")?;
    if !(tube.cfl > 0.0 && tube.cfl <= 1.0) {
        return Err(Error::invalid("cfl", tube.cfl, "in (0, 1]"));
    }
    for (name, values) in [("initial", Some(tube.initial)), ("obstacle", tube.obstacle)] {
        let Some(values) = values else { continue };
        if values.len() != grid.len() {
            return Err(Error::InvalidInput {
                name: name.into(),
                value: format!("{} values", values.len()),
                allowed: format!("one per grid point ({})", grid.len()),
            });
        }
        crate::error::finite_each(name, values)?;
    }
    let n = [grid.shape()[0], grid.shape()[1], grid.shape()[2]];
    let layout = Padded::new(n);
    let thetas = grid.coordinates(2);
    let sincos: Vec<(f64, f64)> = thetas.iter().map(|&t| libm::sincos(t)).collect();
    let dissipation: Vec<[f64; 3]> = sincos.iter().map(|&sc| tube.dynamics.dissipation(sc)).collect();
    let rate = dissipation
        .iter()
        .map(|a| a[0] / grid.spacing(0) + a[1] / grid.spacing(1) + a[2] / grid.spacing(2))
        .fold(0.0, f64::max);
    let time_step = tube.cfl / rate;
    let full = (tube.horizon / time_step).floor() as usize;
    let last = tube.horizon - full as f64 * time_step;
    let steps = full + usize::from(last > 1e-9 * tube.horizon);
    // Each array a block longer than the headings, for the last block of a row.
    let padded = |f: &dyn Fn(usize) -> f64| -> Vec<Real> {
        (0..n[2] + LANES).map(|k| if k < n[2] { f(k) as Real } else { 0.0 }).collect()
    };
    let headings = Headings {
        sin: padded(&|k| sincos[k].0),
        cos: padded(&|k| sincos[k].1),
        alpha_x: padded(&|k| dissipation[k][0]),
        alpha_y: padded(&|k| dissipation[k][1]),
        alpha_theta: dissipation[0][2] as Real,
    };
    let d = &tube.dynamics;
    let coefficients = Coefficients {
        sign: tube.objective.sign() as Real,
        lo: d.speed[0] as Real,
        hi: d.speed[1] as Real,
        turn: (d.omega_max - d.disturbance[1]) as Real,
        speed_disturbance: d.disturbance[0] as Real,
    };
    let inverse = [0, 1, 2].map(|axis| (1.0 / grid.spacing(axis)) as Real);
    let kernel = Step { layout, inverse, coefficients, headings: &headings };
    let mut v: Vec<Real> = vec![0.0; layout.len()];
    let (mut w1, mut w2) = (v.clone(), v.clone());
    layout.pad(tube.initial, &mut v);
    let obstacle = tube.obstacle.map(|g| {
        let mut padded = vec![Real::NEG_INFINITY; layout.len()];
        layout.pad(g, &mut padded);
        padded
    });
    let mut arrival: Vec<f64> = v.iter().map(|&v| if v <= 0.0 { 0.0 } else { f64::INFINITY }).collect();
    let mut before = v.clone();
    let mut elapsed = 0.0;
    for step in 0..steps {
        let dt = (if step < full { time_step } else { last }) as Real;
        layout.fill_ghosts(&mut v);
        kernel.run(&v, &v, &mut w1, Stage { a: 0.0, b: 1.0, dt });
        layout.fill_ghosts(&mut w1);
        kernel.run(&w1, &v, &mut w2, Stage { a: 0.75, b: 0.25, dt });
        layout.fill_ghosts(&mut w2);
        kernel.run(&w2, &v, &mut w1, Stage { a: 1.0 / 3.0, b: 2.0 / 3.0, dt });
        std::mem::swap(&mut v, &mut w1);
        if let Some(g) = &obstacle {
            v.par_iter_mut().zip(g.par_iter()).for_each(|(v, g)| *v = v.max(*g));
        }
        arrival.par_iter_mut().zip(before.par_iter_mut().zip(v.par_iter())).for_each(|(t, (was, now))| {
            if *t == f64::INFINITY && *now <= 0.0 {
                *t = elapsed + f64::from(dt) * f64::from(*was / (*was - *now));
            }
            *was = *now;
        });
        elapsed += f64::from(dt);
        progress(step + 1, steps);
    }
    let arrival = layout.unpad(&arrival);
    Ok(TubeSolution { values: layout.unpad(&v), steps, time_step, arrival })
}
