//! Point-to-point planning by differential flatness of the unicycle.
//!
//! The flat outputs z = (x, y) are polynomials in t meeting the boundary conditions; the
//! state and inputs follow algebraically: θ = atan2(ẏ, ẋ), V = |ż|, ω = (ẋÿ − ẏẍ)/V²,
//! a = (ẋẍ + ẏÿ)/V (Siciliano et al. 2010, §11.5; Levine 2009).
//!
//! At a rest endpoint ż vanishes and θ = atan2(ẏ, ẋ) is undefined. The planner factors the
//! velocity as ż(t) = m(t)·q(t), with m(t) ∈ {1, t, t_f − t, t(t_f − t)} vanishing exactly at
//! the rest endpoints and q(t) ≠ 0 on [0, t_f]. Then θ = atan2(q_y, q_x), V = m|q| and
//! ω = (q × q̇)/|q|² are regular everywhere, rest endpoints included.

use crate::error::{finite, magnitude, non_negative, positive, Error, Result};
use crate::interval::taylor;
use crate::path::{curve_rate_bounds, curve_rates, curve_speed, HeadingTable, Path, PathPoint, PathRates, RateBounds};

/// A boundary state of the extended unicycle: position \[m\], heading \[rad\], speed [m/s].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlatState {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\].
    pub theta: f64,
    /// Forward speed [m/s], ≥ 0 (flat trajectories drive forward).
    pub v: f64,
}

impl FlatState {
    /// A boundary state from its components.
    pub const fn new(x: f64, y: f64, theta: f64, v: f64) -> Self {
        FlatState { x, y, theta, v }
    }

    fn validate(&self, name: &str) -> Result<()> {
        crate::error::coordinate(&format!("{name}.x"), self.x)?;
        crate::error::coordinate(&format!("{name}.y"), self.y)?;
        finite(&format!("{name}.theta"), self.theta)?;
        non_negative(&format!("{name}.v"), self.v, "m/s")?;
        if self.v > crate::error::LARGEST {
            return Err(Error::invalid(format!("{name}.v"), self.v, format!("<= {:e} [m/s]", crate::error::LARGEST)));
        }
        Ok(())
    }
}

/// The polynomial basis of the flat outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// The lecture's cubic: position and velocity at both ends. Needs V > 0 at both ends,
    /// since at rest it leaves the heading free.
    Cubic,
    /// Quintic: position, velocity and acceleration at both ends. A moving end has zero
    /// acceleration (a = ω = 0); a rest end accelerates along its heading, which fixes θ.
    Quintic,
}

/// Options of [`plan`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlatOptions {
    /// The basis; `None` picks the cubic when both ends move and the quintic otherwise.
    pub basis: Option<Basis>,
    /// Tangential acceleration [m/s²] at a rest end (speeding up from the start, slowing
    /// into the goal). `None`: 6·D/t_f², D the start–goal distance, which makes a straight
    /// rest-to-rest motion the cubic profile 3τ² − 2τ³.
    pub rest_acceleration: Option<f64>,
}

/// Coefficients a polynomial can hold: degree ≤ 5 (the quintic).
const COEFFICIENTS: usize = 6;

/// A polynomial Σ c_k t^k of degree < [`COEFFICIENTS`], stored inline so that evaluation is an
/// unrolled Horner scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Poly([f64; COEFFICIENTS]);

impl Poly {
    fn from_slice(c: &[f64]) -> Poly {
        let mut coefficients = [0.0; COEFFICIENTS];
        coefficients[..c.len()].copy_from_slice(c);
        Poly(coefficients)
    }

    fn eval(&self, t: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }

    /// Both polynomials of a pair at t, by Estrin's scheme (c₀ + c₁t) + t²·((c₂ + c₃t) +
    /// t²·(c₄ + c₅t)): half the dependent steps of Horner's, the two polynomials side by side.
    fn eval_pair(pair: &[Poly; 2], t: f64) -> [f64; 2] {
        const { assert!(COEFFICIENTS == 6) };
        let t2 = t * t;
        pair.map(|Poly(c)| {
            let [low, mid, high] = [c[0] + c[1] * t, c[2] + c[3] * t, c[4] + c[5] * t];
            low + t2 * (mid + t2 * high)
        })
    }

    fn derivative(&self) -> Poly {
        Poly(std::array::from_fn(|k| if k + 1 < COEFFICIENTS { (k + 1) as f64 * self.0[k + 1] } else { 0.0 }))
    }

    /// The Taylor coefficients at c: p(c + τ) = Σ t_k τ^k (Horner's shift).
    fn taylor_at(&self, c: f64) -> [f64; COEFFICIENTS] {
        let mut t = self.0;
        for i in 0..COEFFICIENTS - 1 {
            for j in (i..COEFFICIENTS - 1).rev() {
                t[j] += c * t[j + 1];
            }
        }
        t
    }

    /// The quotient of division by t (the constant term, zero by construction, is dropped).
    fn deflate_at_zero(&self) -> Poly {
        Poly(std::array::from_fn(|k| if k + 1 < COEFFICIENTS { self.0[k + 1] } else { 0.0 }))
    }

    /// The quotient q of p = (t_f − t)·q (synthetic division; the remainder, zero by
    /// construction up to rounding, is dropped).
    fn deflate_at(&self, tf: f64) -> Poly {
        let mut quotient = [0.0; COEFFICIENTS];
        let mut carry = 0.0;
        for k in (1..COEFFICIENTS).rev() {
            carry = self.0[k] + carry * tf;
            quotient[k - 1] = -carry;
        }
        Poly(quotient)
    }
}

/// Coefficients of the cubic with p(0)=p0, ṗ(0)=v0, p(T)=p1, ṗ(T)=v1.
fn cubic(p0: f64, v0: f64, p1: f64, v1: f64, t: f64) -> Poly {
    let d = p1 - p0;
    Poly::from_slice(&[p0, v0, (3.0 * d - (2.0 * v0 + v1) * t) / t.powi(2), (-2.0 * d + (v0 + v1) * t) / t.powi(3)])
}

/// Coefficients of the quintic with position, velocity, acceleration given at 0 and T.
fn quintic(p0: f64, v0: f64, a0: f64, p1: f64, v1: f64, a1: f64, t: f64) -> Poly {
    let d = p1 - p0;
    Poly::from_slice(&[
        p0,
        v0,
        0.5 * a0,
        (20.0 * d - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t * t) / (2.0 * t.powi(3)),
        (-30.0 * d + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t * t) / (2.0 * t.powi(4)),
        (12.0 * d - 6.0 * (v1 + v0) * t + (a1 - a0) * t * t) / (2.0 * t.powi(5)),
    ])
}

/// Samples of the cusp check and of the largest turn rate.
const MIN_HEADING_KNOTS: usize = 128;

/// A flat-output trajectory: polynomial x(t), y(t) on [0, t_f] and everything recovered from
/// them. It is a [`Path`] whose parameter is the time t of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatTrajectory {
    start: FlatState,
    goal: FlatState,
    tf: f64,
    basis: Basis,
    z: [Poly; 2],
    zd: [Poly; 2],
    zdd: [Poly; 2],
    /// ż = m(t)·q(t), q ≠ 0 on [0, t_f].
    q: [Poly; 2],
    qd: [Poly; 2],
    qdd: [Poly; 2],
    /// m and ṁ: 1, t, t_f − t or t(t_f − t), vanishing at the rest ends.
    m: [Poly; 2],
    /// The continuous branch of atan2(q), from start.θ (None while planning).
    heading: Option<HeadingTable>,
}

/// The lecture's planning case starts here: at the origin, heading −π/2, at 0.5 m/s.
pub const LECTURE_START: FlatState = FlatState::new(0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.5);
/// The lecture's goal: (5, 5) m, heading −π/2, at 0.5 m/s.
pub const LECTURE_GOAL: FlatState = FlatState::new(5.0, 5.0, -std::f64::consts::FRAC_PI_2, 0.5);
/// The lecture's final time t_f \[s\].
pub const LECTURE_TF: f64 = 15.0;

/// Plans the flat trajectory from `start` to `goal` arriving at `tf` \[s\].
pub fn plan(start: FlatState, goal: FlatState, tf: f64, options: FlatOptions) -> Result<FlatTrajectory> {
    start.validate("start")?;
    goal.validate("goal")?;
    positive("tf", tf, "s")?;
    // The polynomials' coefficients grow as (distance + speeds·tf) / tf^k: past a scale of
    // 1e100 m/s² their derivatives overflow, so a tf that short is refused, named.
    let span = (goal.x - start.x).hypot(goal.y - start.y) + (start.v + goal.v) * tf;
    let shortest = (100.0 * span / crate::error::LARGEST).sqrt();
    if tf < shortest {
        return Err(Error::invalid(
            "tf",
            tf,
            format!(">= {shortest:.3e} [s] for this start and goal (accelerations beyond 1e98 m/s^2)"),
        ));
    }
    let (rest_start, rest_goal) = (start.v == 0.0, goal.v == 0.0);
    let basis = options.basis.unwrap_or(if rest_start || rest_goal { Basis::Quintic } else { Basis::Cubic });
    let distance = (goal.x - start.x).hypot(goal.y - start.y);
    if basis == Basis::Cubic && (rest_start || rest_goal) {
        let (name, v) = if rest_start { ("start.v", start.v) } else { ("goal.v", goal.v) };
        return Err(Error::invalid(
            name,
            v,
            "> 0 [m/s] with the cubic basis, which leaves the heading free at rest; use the quintic basis",
        ));
    }
    let rest_acceleration = match options.rest_acceleration {
        Some(a) => magnitude("rest_acceleration", a, "m/s^2")?,
        None => 6.0 * distance / (tf * tf),
    };
    if (rest_start || rest_goal) && rest_acceleration == 0.0 {
        return Err(Error::Infeasible(
            "start and goal positions coincide with a rest end: a flat trajectory cannot turn in place".into(),
        ));
    }
    let (s0, c0) = libm::sincos(start.theta);
    let (s1, c1) = libm::sincos(goal.theta);
    let a0 = if rest_start { rest_acceleration } else { 0.0 };
    let a1 = if rest_goal { -rest_acceleration } else { 0.0 };
    let axis = |p0: f64, p1: f64, dir0: f64, dir1: f64| match basis {
        Basis::Cubic => cubic(p0, start.v * dir0, p1, goal.v * dir1, tf),
        Basis::Quintic => quintic(p0, start.v * dir0, a0 * dir0, p1, goal.v * dir1, a1 * dir1, tf),
    };
    let z = [axis(start.x, goal.x, c0, c1), axis(start.y, goal.y, s0, s1)];
    let zd = [z[0].derivative(), z[1].derivative()];
    let zdd = [zd[0].derivative(), zd[1].derivative()];
    let deflate = |p: &Poly| {
        let p = if rest_start { p.deflate_at_zero() } else { *p };
        if rest_goal {
            p.deflate_at(tf)
        } else {
            p
        }
    };
    let q = [deflate(&zd[0]), deflate(&zd[1])];
    let qd = [q[0].derivative(), q[1].derivative()];
    let qdd = [qd[0].derivative(), qd[1].derivative()];
    let m = match (rest_start, rest_goal) {
        (false, false) => Poly::from_slice(&[1.0]),
        (true, false) => Poly::from_slice(&[0.0, 1.0]),
        (false, true) => Poly::from_slice(&[tf, -1.0]),
        (true, true) => Poly::from_slice(&[0.0, tf, -1.0]),
    };
    let m = [m, m.derivative()];
    let mut trajectory = FlatTrajectory { start, goal, tf, basis, z, zd, zdd, q, qd, qdd, m, heading: None };
    trajectory.heading = Some(trajectory.heading_table()?);
    // At extreme scales the polynomials lose their boundary conditions to rounding.
    let end = trajectory.flat_outputs(tf);
    let missed = (end[0] - goal.x).hypot(end[1] - goal.y);
    if missed.is_nan() || missed > 1e-6 * (1.0 + distance) {
        return Err(out_of_precision(tf));
    }
    Ok(trajectory)
}

/// The refusal of a final time at which the plan cannot be computed in double precision.
fn out_of_precision(tf: f64) -> Error {
    Error::invalid("tf", tf, "a time at which the plan is computable in double precision [s]")
}

impl FlatTrajectory {
    /// The start state.
    pub fn start(&self) -> FlatState {
        self.start
    }

    /// The goal state.
    pub fn goal(&self) -> FlatState {
        self.goal
    }

    /// Final time t_f \[s\].
    pub fn tf(&self) -> f64 {
        self.tf
    }

    /// The basis used.
    pub fn basis(&self) -> Basis {
        self.basis
    }

    /// Flat outputs and their first two derivatives at t: `[x, y, ẋ, ẏ, ẍ, ÿ]`.
    pub fn flat_outputs(&self, t: f64) -> [f64; 6] {
        let [[x, y], [xd, yd], [xdd, ydd]] = [&self.z, &self.zd, &self.zdd].map(|pair| Poly::eval_pair(pair, t));
        [x, y, xd, yd, xdd, ydd]
    }

    /// The continuous heading at t whose direction is q = `q(t)`.
    fn heading_along(&self, t: f64, q: [f64; 2]) -> f64 {
        self.heading.as_ref().map_or_else(|| libm::atan2(q[1], q[0]), |table| table.heading(t, q))
    }

    /// The heading table from start.θ; refuses a cusp (q = 0).
    fn heading_table(&self) -> Result<HeadingTable> {
        let n = MIN_HEADING_KNOTS;
        let times = (0..=n).map(|k| self.tf * k as f64 / n as f64);
        let norms: Vec<f64> = times.clone().map(|t| self.q[0].eval(t).hypot(self.q[1].eval(t))).collect();
        let omegas: Vec<f64> = times.clone().map(|t| self.rates(t).dtheta_du.abs()).collect();
        if !norms.iter().chain(&omegas).all(|v| v.is_finite()) {
            return Err(out_of_precision(self.tf));
        }
        let peak = norms.iter().cloned().fold(0.0, f64::max);
        if let Some(k) = norms.iter().position(|&q| q <= 1e-9 * peak) {
            return Err(cusp(self.tf * k as f64 / n as f64));
        }
        let omega_peak = omegas.into_iter().fold(0.0, f64::max);
        let direction = |t| Poly::eval_pair(&self.q, t);
        let table = HeadingTable::new((0.0, self.tf), self.start.theta, &direction, omega_peak).ok_or_else(|| {
            Error::Infeasible(format!(
                "the flat trajectory turns at up to {omega_peak:.3e} rad/s, too fast to follow its heading over \
                 tf={:?} s: change tf or the boundary speeds",
                self.tf
            ))
        })?;
        match table.reversal() {
            Some(t) => Err(cusp(t)),
            None => Ok(table),
        }
    }

    /// The continuous heading θ(t) \[rad\], θ(0) = start.θ.
    pub fn heading(&self, t: f64) -> f64 {
        self.heading_along(t, Poly::eval_pair(&self.q, t))
    }
}

/// The error of a flat trajectory that stops and reverses near time t \[s\].
fn cusp(t: f64) -> Error {
    Error::Infeasible(format!(
        "the flat trajectory stops and reverses at t={t:.4} s (a cusp, where its heading flips by pi): a unicycle \
         cannot follow it without turning in place; change tf, the boundary speeds or rest_acceleration"
    ))
}

impl Path for FlatTrajectory {
    fn domain(&self) -> (f64, f64) {
        (0.0, self.tf)
    }

    /// q(t) once for the rates and the heading, the heading's atan2 first.
    fn point(&self, t: f64) -> PathPoint {
        let q = Poly::eval_pair(&self.q, t);
        let theta = self.heading_along(t, q);
        let [[m, m_rate], qd, qdd, [x, y]] =
            [&self.m, &self.qd, &self.qdd, &self.z].map(|pair| Poly::eval_pair(pair, t));
        let rates = curve_rates(m, m_rate, q, qd, qdd);
        // ż = m·q, z̈ = ṁ·q + m·q̇.
        let dz_du = [m * q[0], m * q[1]];
        let d2z_du2 = [m_rate * q[0] + m * qd[0], m_rate * q[1] + m * qd[1]];
        PathPoint {
            x,
            y,
            theta,
            dz_du,
            d2z_du2,
            ds_du: rates.ds_du,
            d2s_du2: rates.d2s_du2,
            dtheta_du: rates.dtheta_du,
            d2theta_du2: rates.d2theta_du2,
        }
    }

    fn pose(&self, t: f64) -> [f64; 3] {
        let [x, y] = Poly::eval_pair(&self.z, t);
        [x, y, self.heading(t)]
    }

    fn position(&self, t: f64) -> [f64; 2] {
        Poly::eval_pair(&self.z, t)
    }

    /// z(t) and V = m|q|, without the heading's atan.
    fn position_and_rate(&self, t: f64) -> ([f64; 2], f64) {
        let [[m, _], q, z] = [&self.m, &self.q, &self.z].map(|pair| Poly::eval_pair(pair, t));
        (z, curve_speed(m, q))
    }

    /// With u = t: ds/du = V = m|q|, d²s/du² = a, dθ/du = ω = (q × q̇)/|q|², d²θ/du² = ω̇.
    fn rates(&self, t: f64) -> PathRates {
        let [[m, m_rate], q, qd, qdd] = [&self.m, &self.q, &self.qd, &self.qdd].map(|pair| Poly::eval_pair(pair, t));
        curve_rates(m, m_rate, q, qd, qdd)
    }

    /// From the Taylor expansions of m and q at the middle of [t0, t1].
    fn rate_bounds(&self, t0: f64, t1: f64) -> Option<RateBounds> {
        let (c, r) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        let [m, m_rate, _] = taylor(&self.m[0].taylor_at(c), r);
        let [[qx, qdx, qddx], [qy, qdy, qddy]] = self.q.map(|p| taylor(&p.taylor_at(c), r));
        curve_rate_bounds(m, m_rate, [qx, qy], [qdx, qdy], [qddx, qddy])
    }
}
