//! Time-optimal timing law of a path under velocity and acceleration bounds.
//!
//! With x = u̇² and the path's ds/du = σ, dθ/du = θ′, every bound of the unicycle is linear in
//! (ü, x): V² = σ²x, ω² = θ′²x, wheel speeds (σ ± bθ′/2)²x (velocity caps on x), and
//! a = σ′x + σü, ω̇ = θ″x + θ′ü (acceleration rows). On a grid with x linear in u between
//! knots (ü constant on each interval), the reachability analysis of TOPP-RA (Pham & Pham
//! 2018, "A new approach to time-optimal path parameterization based on reachability
//! analysis") gives the optimum: a backward pass computes the controllable set K_i of x at
//! each knot by a two-variable linear program, a forward pass takes the largest ü that stays
//! controllable. Each interval's ü must satisfy the acceleration rows at both of its ends, so
//! the bounds hold exactly at every knot, whichever interval a sample falls in. The passes are
//! implicit in ü (the row is imposed where it acts), which keeps them stable at inflection
//! points, where the ω̇ bound is stiff. The grid is refined until the bounds also hold within
//! the tolerance at every interval midpoint.

use std::time::{Duration, Instant};

use crate::error::{non_negative, positive, positive_or_inf, Error, Result};
use crate::model::DiffDrive;
use crate::path::{Path, PathPoint};
use crate::quadrature::uniform_knots;
use crate::timing::PhaseProfile;

/// Bounds of the unicycle along a path. A bound may be `f64::INFINITY` (none), except v_max.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// |V| ≤ v_max [m/s], finite.
    pub v_max: f64,
    /// |ω| ≤ omega_max [rad/s].
    pub omega_max: f64,
    /// |a| ≤ a_max [m/s²].
    pub a_max: f64,
    /// |ω̇| ≤ omega_dot_max [rad/s²].
    pub omega_dot_max: f64,
    /// Wheel-speed limit of a differential drive, if any.
    pub drive: Option<DiffDrive>,
}

impl Limits {
    fn validate(&self) -> Result<()> {
        positive("v_max", self.v_max, "m/s")?;
        positive_or_inf("omega_max", self.omega_max, "rad/s")?;
        positive_or_inf("a_max", self.a_max, "m/s^2")?;
        positive_or_inf("omega_dot_max", self.omega_dot_max, "rad/s^2")?;
        Ok(())
    }
}

/// The bound that limits the profile at a knot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ActiveBound {
    /// No bound is active (the profile is between two limiting arcs).
    None,
    /// |V| = v_max.
    Speed,
    /// |ω| = omega_max.
    TurnRate,
    /// A wheel at its speed limit.
    WheelSpeed,
    /// |a| = a_max.
    Acceleration,
    /// |ω̇| = omega_dot_max.
    TurnAcceleration,
}

impl ActiveBound {
    /// The name of the bound's parameter (`"none"` for none).
    pub fn name(&self) -> &'static str {
        match self {
            ActiveBound::None => "none",
            ActiveBound::Speed => "v_max",
            ActiveBound::TurnRate => "omega_max",
            ActiveBound::WheelSpeed => "wheel_speed_max",
            ActiveBound::Acceleration => "a_max",
            ActiveBound::TurnAcceleration => "omega_dot_max",
        }
    }
}

/// Rounds of refinement at the intervals where the active bound switches.
const SWITCH_ROUNDS: usize = 2;
/// Parts an interval is split into when refined.
const SPLIT: usize = 8;

/// Options of [`time_optimal`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalOptions {
    /// Number of uniform grid intervals before refinement, ≥ 2.
    pub grid: usize,
    /// Largest bound ratio allowed at interval midpoints (0.01: within 1 %).
    pub between_tolerance: f64,
    /// Largest number of grid intervals the refinement may reach.
    pub max_grid: usize,
}

impl Default for OptimalOptions {
    fn default() -> Self {
        OptimalOptions { grid: 1000, between_tolerance: 0.01, max_grid: 1_000_000 }
    }
}

/// A time-optimal timing law and how it was found.
#[derive(Debug, Clone)]
pub struct TimeOptimal {
    /// The timing law (a phase-plane profile on the final grid).
    pub law: PhaseProfile,
    /// The bound active at each knot.
    pub active: Vec<ActiveBound>,
    /// Largest ratio |value|/bound over the interval midpoints (≤ 1 + tolerance).
    pub between_ratio: f64,
    /// Rounds of local grid refinement.
    pub refinements: usize,
    /// Wall time of the computation.
    pub elapsed: Duration,
}

/// An interval [lo, hi] of x = u̇².
type Interval = [f64; 2];

/// Lines p + q·x bounding ü from one side.
#[derive(Clone, Copy)]
struct Lines {
    p: [f64; 5],
    q: [f64; 5],
    row: [usize; 5],
    len: usize,
}

impl Lines {
    const EMPTY: Lines = Lines { p: [0.0; 5], q: [0.0; 5], row: [0; 5], len: 0 };

    fn push(&mut self, p: f64, q: f64, row: usize) {
        self.p[self.len] = p;
        self.q[self.len] = q;
        self.row[self.len] = row;
        self.len += 1;
    }

    fn min_at(&self, x: f64) -> f64 {
        (0..self.len).map(|k| self.p[k] + self.q[k] * x).fold(f64::INFINITY, f64::min)
    }
}

/// The per-interval data: acceleration rows |α·ü + β·x| ≤ bound, the velocity cap on x.
#[derive(Clone, Copy)]
struct Stage {
    rows: [[f64; 3]; 4],
    rows_len: usize,
    cap: f64,
    step: f64, // 2Δu
}

impl Stage {
    /// ü bounds as lines in x from the rows and the next knot's set; x bounds of rows with
    /// α = 0 go into `x_range`.
    fn lines(&self, next: Interval, x_range: &mut Interval) -> (Lines, Lines) {
        let (mut lower, mut upper) = (Lines::EMPTY, Lines::EMPTY);
        for (k, &[alpha, beta, bound]) in self.rows[..self.rows_len].iter().enumerate() {
            if alpha == 0.0 {
                if beta != 0.0 {
                    x_range[1] = x_range[1].min(bound / beta.abs());
                }
                continue;
            }
            let (p_lo, p_hi) = if alpha > 0.0 { (-bound / alpha, bound / alpha) } else { (bound / alpha, -bound / alpha) };
            lower.push(p_lo, -beta / alpha, k);
            upper.push(p_hi, -beta / alpha, k);
        }
        let inv = 1.0 / self.step;
        lower.push(next[0] * inv, -inv, usize::MAX);
        if next[1].is_finite() {
            upper.push(next[1] * inv, -inv, usize::MAX);
        }
        (lower, upper)
    }

    /// The set of x at this knot from which some ü keeps every row and reaches `next`.
    fn controllable(&self, next: Interval) -> Option<Interval> {
        let mut range = [0.0, self.cap];
        let (lower, upper) = self.lines(next, &mut range);
        for j in 0..lower.len {
            for k in 0..upper.len {
                if lower.row[j] == upper.row[k] && lower.row[j] != usize::MAX {
                    continue; // both sides of one row: always compatible
                }
                let (c, d) = (lower.q[j] - upper.q[k], upper.p[k] - lower.p[j]);
                if c > 0.0 {
                    range[1] = range[1].min(d / c);
                } else if c < 0.0 {
                    range[0] = range[0].max(d / c);
                } else if d < 0.0 {
                    return None;
                }
            }
        }
        (range[0] <= range[1] * (1.0 + 1e-12) + 1e-300).then_some([range[0], range[1].max(range[0])])
    }

    /// The largest ü at x that keeps every row and reaches `next`.
    fn greatest_accel(&self, x: f64, next: Interval) -> f64 {
        let mut range = [0.0, f64::INFINITY];
        let (_, upper) = self.lines(next, &mut range);
        upper.min_at(x)
    }
}

/// Velocity caps at a path point: (cap on x, the bound that sets it).
fn velocity_cap(p: &PathPoint, limits: &Limits) -> (f64, ActiveBound) {
    // The faster wheel turns at (|V| + b|ω|/2)/r.
    let wheel = limits.drive.map_or(f64::INFINITY, |d| {
        d.wheel_speed_max() * d.wheel_radius() / (p.ds_du.abs() + 0.5 * d.track_width() * p.dtheta_du.abs())
    });
    [
        (limits.v_max / p.ds_du.abs(), ActiveBound::Speed),
        (limits.omega_max / p.dtheta_du.abs(), ActiveBound::TurnRate),
        (wheel, ActiveBound::WheelSpeed),
    ]
    .into_iter()
    .fold((f64::INFINITY, ActiveBound::None), |m, (c, b)| if c * c < m.0 { (c * c, b) } else { m })
}

/// Ratios |value|/bound of every bound at a point with x = u̇² and ü, with their names.
fn bound_ratios(p: &PathPoint, x: f64, accel: f64, limits: &Limits) -> [(f64, ActiveBound); 5] {
    let rate = x.max(0.0).sqrt();
    let wheel = limits.drive.map_or(0.0, |d| {
        let [l, r] = d.wheel_speeds(p.ds_du * rate, p.dtheta_du * rate);
        l.abs().max(r.abs()) / d.wheel_speed_max()
    });
    [
        ((p.ds_du * rate).abs() / limits.v_max, ActiveBound::Speed),
        ((p.dtheta_du * rate).abs() / limits.omega_max, ActiveBound::TurnRate),
        (wheel, ActiveBound::WheelSpeed),
        ((p.d2s_du2 * x + p.ds_du * accel).abs() / limits.a_max, ActiveBound::Acceleration),
        ((p.d2theta_du2 * x + p.dtheta_du * accel).abs() / limits.omega_dot_max, ActiveBound::TurnAcceleration),
    ]
}

fn worst(ratios: &[(f64, ActiveBound); 5]) -> (f64, ActiveBound) {
    ratios.iter().copied().fold((0.0, ActiveBound::None), |m, c| if c.0 > m.0 { c } else { m })
}

/// x at an end of the path for a speed v [m/s]; `None` where the parameterization is at rest
/// (ds/du = 0), where every x gives V = 0.
fn end_condition(p: &PathPoint, v: f64, name: &str) -> Result<Option<f64>> {
    if p.ds_du == 0.0 {
        if v != 0.0 {
            return Err(Error::Infeasible(format!("{name}={v:?} m/s is impossible: the path is at rest at that end")));
        }
        return Ok(None);
    }
    Ok(Some((v / p.ds_du).powi(2)))
}

/// The profile x_k on one grid; the knots' path points are given.
fn solve_grid(knots: &[f64], points: &[PathPoint], limits: &Limits, ends: [Option<f64>; 2], v_ends: [f64; 2]) -> Result<Vec<f64>> {
    let n = knots.len() - 1;
    let caps: Vec<(f64, ActiveBound)> = points.iter().map(|p| velocity_cap(p, limits)).collect();
    let stage = |i: usize| {
        let (a, b) = (&points[i], &points[i + 1]);
        let step = 2.0 * (knots[i + 1] - knots[i]);
        let mut rows = [[0.0; 3]; 4];
        let mut len = 0;
        for (alpha0, beta0, alpha1, beta1, bound) in [
            (a.ds_du, a.d2s_du2, b.ds_du, b.d2s_du2, limits.a_max),
            (a.dtheta_du, a.d2theta_du2, b.dtheta_du, b.d2theta_du2, limits.omega_dot_max),
        ] {
            if bound.is_finite() {
                rows[len] = [alpha0, beta0, bound];
                // At the far end x = x_i + step·ü: (α1 + step·β1)·ü + β1·x_i.
                rows[len + 1] = [alpha1 + step * beta1, beta1, bound];
                len += 2;
            }
        }
        Stage { rows, rows_len: len, cap: caps[i].0, step }
    };
    let last = ends[1].map_or([0.0, caps[n].0], |x| [x, x]);
    if last[0] > caps[n].0 * (1.0 + 1e-12) {
        let bound = caps[n].1.name();
        return Err(Error::Infeasible(format!("v_end={:?} m/s exceeds the bound {bound} at the end of the path", v_ends[1])));
    }
    let mut sets = vec![[0.0; 2]; n + 1];
    sets[n] = last;
    for i in (0..n).rev() {
        sets[i] = stage(i).controllable(sets[i + 1]).ok_or_else(|| {
            Error::Infeasible(format!(
                "no timing law meets the bounds: from u={:?} the path cannot reach its end at v_end={:?} m/s",
                knots[i], v_ends[1]
            ))
        })?;
    }
    let x0 = match ends[0] {
        Some(x) => x,
        None if sets[0][1].is_finite() => sets[0][1],
        None => return Err(Error::Infeasible("the speed at the start is unbounded: set a finite omega_max or a_max".into())),
    };
    if x0 > caps[0].0 * (1.0 + 1e-12) {
        let bound = caps[0].1.name();
        return Err(Error::Infeasible(format!("v_start={:?} m/s exceeds the bound {bound} at the start of the path", v_ends[0])));
    }
    if x0 > sets[0][1] * (1.0 + 1e-9) + 1e-300 || x0 < sets[0][0] * (1.0 - 1e-9) {
        return Err(Error::Infeasible(format!(
            "v_start={:?} m/s cannot be brought within the bounds in time: the path allows at most {:?} m/s there",
            v_ends[0],
            sets[0][1].sqrt() * points[0].ds_du
        )));
    }
    let mut x = Vec::with_capacity(n + 1);
    x.push(x0);
    for i in 0..n {
        let s = stage(i);
        let accel = s.greatest_accel(x[i], sets[i + 1]);
        x.push((x[i] + s.step * accel).clamp(sets[i + 1][0], sets[i + 1][1]));
    }
    Ok(x)
}

/// The time-optimal timing law of `path` under `limits`, from speed `v_start` to `v_end`
/// [m/s] (≥ 0). At an end where the path's parameterization is at rest (ds/du = 0) the speed
/// must be 0 and the law is free there.
pub fn time_optimal(path: &dyn Path, limits: &Limits, v_start: f64, v_end: f64, options: OptimalOptions) -> Result<TimeOptimal> {
    let clock = Instant::now();
    limits.validate()?;
    non_negative("v_start", v_start, "m/s")?;
    non_negative("v_end", v_end, "m/s")?;
    if options.grid < 2 {
        return Err(Error::invalid("grid", options.grid as f64, ">= 2 (intervals)"));
    }
    positive("between_tolerance", options.between_tolerance, "")?;
    let domain = path.domain();
    let ends = [
        end_condition(&path.point(domain.0), v_start, "v_start")?,
        end_condition(&path.point(domain.1), v_end, "v_end")?,
    ];
    let mut knots: Vec<f64> = uniform_knots(domain, options.grid).collect();
    let mut refinements = 0;
    loop {
        let points: Vec<PathPoint> = knots.iter().map(|&u| path.point(u)).collect();
        let x = solve_grid(&knots, &points, limits, ends, [v_start, v_end])?;
        let n = knots.len() - 1;
        let accel: Vec<f64> = (0..n).map(|i| (x[i + 1] - x[i]) / (2.0 * (knots[i + 1] - knots[i]))).collect();
        let active: Vec<ActiveBound> = (0..=n)
            .map(|i| {
                let (ratio, bound) = worst(&bound_ratios(&points[i], x[i], accel[i.min(n - 1)], limits));
                if ratio >= 1.0 - 1e-6 {
                    bound
                } else {
                    ActiveBound::None
                }
            })
            .collect();
        let midpoint_ratio: Vec<f64> = (0..n)
            .map(|i| {
                let p = path.point(0.5 * (knots[i] + knots[i + 1]));
                worst(&bound_ratios(&p, 0.5 * (x[i] + x[i + 1]), accel[i], limits)).0
            })
            .collect();
        // Split the intervals that break a bound between knots and, in the first rounds, those
        // where the active bound switches (a switch inside an interval costs O(Δu²) of time).
        let split: Vec<bool> = (0..n)
            .map(|i| {
                midpoint_ratio[i] > 1.0 + options.between_tolerance
                    || (refinements < SWITCH_ROUNDS && active[i] != active[i + 1])
            })
            .collect();
        let between_ratio = midpoint_ratio.iter().copied().fold(0.0, f64::max);
        let added = split.iter().filter(|&&s| s).count() * (SPLIT - 1);
        if added == 0 || n + added > options.max_grid {
            let rates: Vec<f64> = x.iter().map(|v| v.max(0.0).sqrt()).collect();
            let law = PhaseProfile::new(knots, &rates)?;
            return Ok(TimeOptimal { law, active, between_ratio, refinements, elapsed: clock.elapsed() });
        }
        let mut refined = Vec::with_capacity(n + added + 1);
        for i in 0..n {
            refined.push(knots[i]);
            if split[i] {
                refined.extend((1..SPLIT).map(|k| knots[i] + (knots[i + 1] - knots[i]) * k as f64 / SPLIT as f64));
            }
        }
        refined.push(knots[n]);
        knots = refined;
        refinements += 1;
    }
}
