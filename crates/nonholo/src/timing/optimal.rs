//! Time-optimal timing law of a path under velocity and acceleration bounds that hold at every
//! instant, not only at grid knots.
//!
//! With x = u̇² and the path's ds/du = σ, dθ/du = θ′, every bound of the unicycle is linear in
//! (ü, x) (see [`super::constraint`]). On a grid with x linear in u between knots (ü constant
//! on each interval, which is the law returned), the reachability analysis of TOPP-RA (Pham &
//! Pham 2018, "A new approach to time-optimal path parameterization based on reachability
//! analysis") gives the optimum: a backward pass computes the controllable set K_i of x at
//! each knot by a two-variable linear program, a forward pass takes the largest ü that stays
//! controllable. The passes are implicit in ü, which keeps them stable at inflection points,
//! where the ω̇ bound is stiff.
//!
//! Between knots a bound is held by its enclosure over the interval: a velocity cap from the
//! largest rate there, and an acceleration row |α·ü + β·x| ≤ b at every corner of the box of
//! α, β and x (x between its knot values): α·ü + β·x is multilinear in them, so its extremes
//! over the box are corners. The grid has knots at the path's breakpoints, so that each
//! interval is smooth, and is refined where the active bound switches.
//!
//! An acceleration row bounds the rate of α·u̇ (a = d(σu̇)/dt, ω̇ = d(θ′u̇)/dt), which is finite
//! only where α·u̇ is continuous. Where α jumps at a breakpoint (a line joined to an arc: κ, so
//! ω = κV, steps), the law must come to rest there: x = 0 at that knot.

use std::time::{Duration, Instant};

use super::constraint::{robot_constraints, Constraint};
use crate::error::{count_in, non_negative, positive, positive_or_inf, Error, Result, MAX_STEPS};
use crate::path::{Path, PathRates, RateBounds};
use crate::quadrature::uniform_knots;
use crate::robot::Robot;
use crate::timing::PhaseProfile;

/// Intervals narrower than this fraction of the domain are not split further.
const MIN_WIDTH: f64 = 1e-9;
/// Parts an interval is split into when refined.
const SPLIT: usize = 16;
/// Knots graded towards each end of the path, at 1/16, 1/256, … of the first interval.
const END_GRADING: usize = 5;
/// The relative excess of a bound that is let pass (rounding, the width of an end interval).
const SLACK: f64 = 1e-6;

/// Where the bounds are imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// At every instant of the law, by the enclosures of the path's rates on each interval.
    Everywhere,
    /// At the knots only (TOPP-RA's collocation): faster to solve, exceeded between knots by
    /// O(Δu).
    AtKnots,
}

/// Options of [`time_optimal`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalOptions {
    /// Number of uniform grid intervals before refinement, ≥ 2 (the path's breakpoints are
    /// added).
    pub grid: usize,
    /// Where the bounds hold.
    pub hold: Hold,
    /// Rounds of refinement (0: none): an interval is split where the active bound switches
    /// inside it, or where the enclosure of the active bound is looser than `tolerance`.
    pub rounds: usize,
    /// The looseness an enclosure may have where its bound is active, relative to the bound:
    /// the price, in duration, of holding the bounds between knots.
    pub tolerance: f64,
    /// Largest number of grid intervals the refinement may reach.
    pub max_grid: usize,
    /// `v_start` is the speed the robot has, and the law may start slower: where the bounds do
    /// not allow `v_start` at the start of the path, the law starts at the fastest speed they
    /// allow there (replanning in motion, the tracker brakes to it) instead of failing.
    pub slow_start: bool,
}

impl Default for OptimalOptions {
    fn default() -> Self {
        OptimalOptions {
            grid: 1000,
            hold: Hold::Everywhere,
            rounds: 2,
            tolerance: 1e-3,
            max_grid: 1_000_000,
            slow_start: false,
        }
    }
}

/// A time-optimal timing law and how it was found.
#[derive(Debug, Clone)]
pub struct TimeOptimal {
    /// The timing law (a phase-plane profile on the final grid).
    pub law: PhaseProfile,
    /// The name of the bound active at each knot (`"none"` where none is).
    pub active: Vec<&'static str>,
    /// The speed V at each knot [m/s].
    pub speed: Vec<f64>,
    /// `None` when every bound holds at every instant of the law; otherwise why it is only
    /// guaranteed at the knots.
    pub caveat: Option<String>,
    /// Rounds of local grid refinement.
    pub refinements: usize,
    /// Wall time of the computation.
    pub elapsed: Duration,
}

/// An interval [lo, hi] of x = u̇².
type Reach = [f64; 2];

/// A grid knot: its parameter and the path's rates there.
#[derive(Clone, Copy)]
struct Knot {
    u: f64,
    rates: PathRates,
}

/// A row of a stage in discrete form: with ü = (x_b − x_a)/(2Δu), a corner of an acceleration
/// row becomes c·x_b = e·x_a ± 2Δu·bound, that is x_b ∈ [g·x_a − R, g·x_a + R].
#[derive(Clone, Copy)]
struct StageRow {
    gain: f64,
    inv_gain: f64,
    span: f64,
    constraint: usize,
}

/// The interval between two knots: its rows (a range of the solver's row arena), the cap on
/// x over it with the constraint that sets it, and the cap on x_a from the rows themselves.
#[derive(Clone, Copy)]
struct Stage {
    rows: (usize, usize),
    cap: (f64, Option<usize>),
    x_max: f64,
    /// Whether the path enclosed its rates there (else the bounds hold at the knots only).
    enclosed: bool,
}

/// The grid, its stages and the constraints: everything one solve needs.
struct Grid<'a> {
    path: &'a dyn Path,
    constraints: &'a [&'a dyn Constraint],
    hold: Hold,
    knots: Vec<Knot>,
    stages: Vec<Stage>,
    rows: Vec<StageRow>,
    /// The cap on x at each knot, and the constraint that sets it.
    caps: Vec<(f64, Option<usize>)>,
    /// The breakpoints where a row's α jumps, each with the constraint whose row it is: the law
    /// rests there.
    joints: &'a [(f64, usize)],
}

impl<'a> Grid<'a> {
    fn new(
        path: &'a dyn Path,
        constraints: &'a [&'a dyn Constraint],
        joints: &'a [(f64, usize)],
        hold: Hold,
        us: Vec<f64>,
    ) -> Self {
        let mut rates = Vec::with_capacity(us.len());
        path.extend_rates(&us, &mut rates);
        let knots: Vec<Knot> = us.into_iter().zip(rates).map(|(u, rates)| Knot { u, rates }).collect();
        let mut grid = Grid::empty(path, constraints, joints, hold, knots.len());
        grid.knots = knots;
        for i in 0..grid.knots.len() - 1 {
            grid.push_stage(grid.knots[i], grid.knots[i + 1]);
        }
        grid.set_caps();
        grid
    }

    fn empty(
        path: &'a dyn Path,
        constraints: &'a [&'a dyn Constraint],
        joints: &'a [(f64, usize)],
        hold: Hold,
        capacity: usize,
    ) -> Self {
        let (mut stages, mut rows) = SPARE.with(|spare| spare.borrow_mut().pop()).unwrap_or_default();
        stages.clear();
        rows.clear();
        stages.reserve(capacity);
        Grid { path, constraints, hold, knots: Vec::with_capacity(capacity), stages, rows, caps: Vec::new(), joints }
    }

    /// The grid with interval i split into `parts[i]` equal parts; the other intervals' stages
    /// are kept.
    fn refine(&self, parts: &[usize]) -> Self {
        let inside: Vec<f64> = parts
            .iter()
            .enumerate()
            .filter(|(_, &p)| p > 1)
            .flat_map(|(i, &p)| {
                let (a, b) = (self.knots[i].u, self.knots[i + 1].u);
                (1..p).map(move |k| a + (b - a) * k as f64 / p as f64)
            })
            .collect();
        let mut rates = Vec::with_capacity(inside.len());
        self.path.extend_rates(&inside, &mut rates);
        let mut added = inside.into_iter().zip(rates).map(|(u, rates)| Knot { u, rates });
        let mut grid = Grid::empty(self.path, self.constraints, self.joints, self.hold, self.knots.len() + added.len());
        for (i, &p) in parts.iter().enumerate() {
            grid.knots.push(self.knots[i]);
            if p == 1 {
                let mut stage = self.stages[i];
                let rows = &self.rows[stage.rows.0..stage.rows.1];
                stage.rows = (grid.rows.len(), grid.rows.len() + rows.len());
                grid.rows.extend_from_slice(rows);
                grid.stages.push(stage);
                continue;
            }
            for _ in 1..p {
                let knot = added.next().expect("one knot per part");
                grid.push_stage(*grid.knots.last().expect("the interval's start"), knot);
                grid.knots.push(knot);
            }
            grid.push_stage(*grid.knots.last().expect("the last part's start"), self.knots[i + 1]);
        }
        grid.knots.push(self.knots[self.knots.len() - 1]);
        grid.set_caps();
        grid
    }

    /// Builds and appends the stage of the interval [a, b].
    fn push_stage(&mut self, a: Knot, b: Knot) {
        // Each enclosure with the ends of the interval its corners are imposed at.
        let at = |k: &Knot| RateBounds::at(&k.rates);
        let (sides, enclosed) = match self.hold {
            Hold::AtKnots => ([(at(&a), [true, false]), (at(&b), [false, true])], true),
            Hold::Everywhere => {
                let bounds = self.path.rate_bounds(a.u, b.u);
                let enclosed = bounds.is_some();
                let bounds = bounds.unwrap_or_else(|| at(&a).hull(at(&b)));
                ([(bounds, [true, true]), (bounds, [false, false])], enclosed)
            }
        };
        let sides = if self.hold == Hold::AtKnots { &sides[..] } else { &sides[..1] };
        let mut stage = self.stage(a.u, b.u, sides);
        stage.enclosed = enclosed;
        self.stages.push(stage);
    }

    /// A knot's cap: its own point's (at knots), or the caps of the intervals on either side;
    /// 0 at a joint.
    fn set_caps(&mut self) {
        let n = self.stages.len();
        self.caps = match self.hold {
            Hold::AtKnots => self.knots.iter().map(|k| self.cap(&RateBounds::at(&k.rates))).collect(),
            Hold::Everywhere => (0..=n)
                .map(|i| {
                    let sides = [i.checked_sub(1), (i < n).then_some(i)];
                    sides.into_iter().flatten().map(|s| self.stages[s].cap).fold(NO_CAP, tighter)
                })
                .collect(),
        };
        for &(u, k) in self.joints {
            let i = self.knots.partition_point(|knot| knot.u < u);
            self.caps[i] = (0.0, Some(k));
        }
    }

    /// The cap on x over rates in `bounds`, and the constraint that sets it.
    fn cap(&self, bounds: &RateBounds) -> (f64, Option<usize>) {
        self.constraints.iter().enumerate().map(|(k, c)| (c.cap(bounds), Some(k))).fold(NO_CAP, tighter)
    }

    /// The stage of [u_a, u_b] from enclosures of the rates, each imposed at the ends marked
    /// (x at a, x at b).
    fn stage(&mut self, u_a: f64, u_b: f64, sides: &[(RateBounds, [bool; 2])]) -> Stage {
        let step = 2.0 * (u_b - u_a);
        let start = self.rows.len();
        // At the knots, each knot has its own cap; else the interval's holds at both of its ends.
        let cap = if self.hold == Hold::Everywhere { self.cap(&sides[0].0) } else { NO_CAP };
        let mut stage = Stage { rows: (start, start), cap, x_max: f64::INFINITY, enclosed: true };
        for (k, constraint) in self.constraints.iter().enumerate() {
            for (bounds, at) in sides {
                let Some(row) = constraint.row(bounds) else { continue };
                let bound = row.bound * step;
                for alpha in corners(row.alpha.lo, row.alpha.hi) {
                    for beta in corners(row.beta.lo, row.beta.hi) {
                        // x at a: α·(x_b − x_a) + β·2Δu·x_a; x at b: α·(x_b − x_a) + β·2Δu·x_b.
                        if at[0] {
                            self.push_row(&mut stage, alpha, alpha - beta * step, bound, k);
                        }
                        if at[1] && !(at[0] && beta == 0.0) {
                            self.push_row(&mut stage, alpha + beta * step, alpha, bound, k);
                        }
                    }
                }
            }
        }
        stage.rows.1 = self.rows.len();
        // Two rows' ranges of x_b overlap where |g_j − g_k|·x_a ≤ R_j + R_k.
        let rows = &self.rows[stage.rows.0..stage.rows.1];
        for (j, first) in rows.iter().enumerate() {
            for second in &rows[j + 1..] {
                let (reach, gap) = (first.span + second.span, (first.gain - second.gain).abs());
                if reach < stage.x_max * gap {
                    stage.x_max = reach / gap;
                }
            }
        }
        stage
    }

    /// Adds the row c·x_b = e·x_a ± bound of constraint k (a row with c = 0 caps x_a instead).
    /// (With β = 0 the rows at a and at b coincide, and only one is added.)
    fn push_row(&mut self, stage: &mut Stage, c: f64, e: f64, bound: f64, k: usize) {
        if c == 0.0 {
            if e != 0.0 {
                stage.x_max = stage.x_max.min(bound / e.abs());
            }
            return;
        }
        let inv_c = 1.0 / c;
        self.rows.push(StageRow { gain: e * inv_c, inv_gain: c / e, span: bound * inv_c.abs(), constraint: k });
    }

    /// How much looser than at the knots constraint k is held on interval i from x_a to x_b,
    /// relative to its bound: 1 − √(cap over the interval / the larger cap of its ends) for a
    /// cap, the
    /// spread of α·ü + β·x over the enclosure for a row.
    fn looseness(&self, i: usize, k: usize, x_a: f64, x_b: f64) -> f64 {
        let constraint = self.constraints[k];
        let (a, b) = (&self.knots[i], &self.knots[i + 1]);
        let Some(bounds) = self.path.rate_bounds(a.u, b.u) else { return 0.0 };
        let at_ends = constraint.cap(&RateBounds::at(&a.rates)).max(constraint.cap(&RateBounds::at(&b.rates)));
        let mut loose = 0.0;
        if at_ends.is_finite() && at_ends > 0.0 {
            loose = 1.0 - (constraint.cap(&bounds) / at_ends).sqrt();
        }
        if let Some(row) = constraint.row(&bounds) {
            let accel = (x_b - x_a) / (2.0 * (b.u - a.u));
            let spread = (row.alpha.hi - row.alpha.lo) * accel.abs() + (row.beta.hi - row.beta.lo) * x_a.max(x_b);
            loose = f64::max(loose, spread / row.bound);
        }
        loose
    }

    fn name(&self, constraint: Option<usize>) -> &'static str {
        constraint.map_or("none", |k| self.constraints[k].name())
    }

    /// The x at knot a of `stage` from which some ü keeps every row and reaches `next` at knot
    /// b: the linear program in (x_a, x_b), per row x_a ∈ [(next_lo − R)/g, (next_hi + R)/g].
    fn controllable(&self, stage: &Stage, x_cap: f64, next: Reach) -> Option<Reach> {
        let (mut low, mut high) = (0.0, stage.x_max.min(x_cap));
        for row in &self.rows[stage.rows.0..stage.rows.1] {
            let (mut lo, mut hi) = ((next[0] - row.span) * row.inv_gain, (next[1] + row.span) * row.inv_gain);
            if row.inv_gain < 0.0 {
                (lo, hi) = (hi, lo);
            }
            // g = 0 gives 1/g = ±∞ and maybe a NaN bound, which the comparisons skip: the
            // range is then all or nothing, as it should be.
            if lo > low {
                low = lo;
            }
            if hi < high {
                high = hi;
            }
        }
        (low <= high * (1.0 + 1e-12) + 1e-300).then_some([low, if high > low { high } else { low }])
    }

    /// The largest x_b that every row of `stage` allows from x_a, within `next`.
    fn reach(&self, stage: &Stage, x: f64, next: Reach) -> f64 {
        let mut best = next[1];
        for row in &self.rows[stage.rows.0..stage.rows.1] {
            let top = row.gain * x + row.span;
            if top < best {
                best = top;
            }
        }
        if best > next[0] {
            best
        } else {
            next[0]
        }
    }

    /// The constraint of a row of `stage` at its bound from x_a to x_b, or none.
    fn active_row(&self, stage: &Stage, x_a: f64, x_b: f64) -> Option<usize> {
        self.rows[stage.rows.0..stage.rows.1]
            .iter()
            .find(|row| (x_b - row.gain * x_a).abs() >= (1.0 - 1e-6) * row.span)
            .map(|row| row.constraint)
    }
}

impl Drop for Grid<'_> {
    /// Hands the stage and row arrays to the next solve on this thread (small ones only).
    fn drop(&mut self) {
        let buffers = (std::mem::take(&mut self.stages), std::mem::take(&mut self.rows));
        let bytes = buffers.0.capacity() * std::mem::size_of::<Stage>()
            + buffers.1.capacity() * std::mem::size_of::<StageRow>();
        if bytes <= SPARE_BYTES {
            SPARE.with(|spare| {
                let mut spare = spare.borrow_mut();
                if spare.len() < 2 {
                    spare.push(buffers);
                }
            });
        }
    }
}

/// Largest buffers kept for the next solve on a thread.
const SPARE_BYTES: usize = 4 << 20;

thread_local! {
    /// The arrays of earlier solves on this thread. A solve's arrays are a few hundred kB, which
    /// the allocator would hand back to the system and fault in again at every call: that cost
    /// as much as the solve itself at 1000 knots.
    static SPARE: std::cell::RefCell<Vec<(Vec<Stage>, Vec<StageRow>)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A cap on x with the constraint that sets it; none yet.
const NO_CAP: (f64, Option<usize>) = (f64::INFINITY, None);

/// The tighter of two caps (the first of equal ones).
fn tighter(best: (f64, Option<usize>), cap: (f64, Option<usize>)) -> (f64, Option<usize>) {
    if cap.0 < best.0 {
        cap
    } else {
        best
    }
}

/// Relative size of a jump of a row's α at a breakpoint that is taken for rounding (a C¹
/// spline's pieces meeting), against the largest |α| on either side of any breakpoint.
const JUMP: f64 = 1e-9;

/// The breakpoints where the α of some constraint's row jumps, with that constraint (the first
/// one): there α·u̇ is continuous only at u̇ = 0.
fn joints(path: &dyn Path, constraints: &[&dyn Constraint], breakpoints: &[f64]) -> Vec<(f64, usize)> {
    let sides: Vec<f64> = breakpoints.iter().flat_map(|&b| [just_below(b), b]).collect();
    let mut rates = Vec::with_capacity(sides.len());
    path.extend_rates(&sides, &mut rates);
    let alpha = |k: usize, rates: &PathRates| constraints[k].row(&RateBounds::at(rates)).map(|row| row.alpha.lo);
    let scales: Vec<f64> = (0..constraints.len())
        .map(|k| rates.iter().filter_map(|r| alpha(k, r)).fold(0.0, |m: f64, a| m.max(a.abs())))
        .collect();
    breakpoints
        .iter()
        .zip(rates.chunks_exact(2))
        .filter_map(|(&b, side)| {
            (0..constraints.len()).find_map(|k| {
                let (left, right) = (alpha(k, &side[0])?, alpha(k, &side[1])?);
                ((left - right).abs() > JUMP * scales[k]).then_some((b, k))
            })
        })
        .collect()
}

/// The largest double below the finite `x`: where a path evaluates its piece left of a
/// breakpoint (`f64::next_down` is newer than the crate's Rust).
fn just_below(x: f64) -> f64 {
    match x {
        0.0 => -f64::from_bits(1),
        x if x > 0.0 => f64::from_bits(x.to_bits() - 1),
        x => f64::from_bits(x.to_bits() + 1),
    }
}

/// The corners of an enclosure: one value for a point, both ends otherwise.
fn corners(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    std::iter::once(lo).chain((hi != lo).then_some(hi))
}

/// x at an end of the path for a speed v [m/s]; `None` where the parameterization is at rest
/// (ds/du = 0), where every x gives V = 0.
fn end_condition(p: &PathRates, v: f64, name: &str) -> Result<Option<f64>> {
    if p.ds_du == 0.0 {
        if v != 0.0 {
            return Err(Error::Infeasible(format!("{name}={v:?} m/s is impossible: the path is at rest at that end")));
        }
        return Ok(None);
    }
    Ok(Some((v / p.ds_du).powi(2)))
}

/// The ends of a solve: the x at each end (`None`: free at a rest end), the speeds asked for,
/// and whether the start may be slower.
struct Ends {
    x: [Option<f64>; 2],
    v: [f64; 2],
    slow_start: bool,
}

/// The optimal x_k on one grid and the bound active at each knot: backward pass of
/// controllable sets, forward greedy pass.
fn solve_grid(grid: &Grid, ends: &Ends, sets: &mut Vec<Reach>) -> Result<(Vec<f64>, Vec<Option<usize>>)> {
    let n = grid.knots.len() - 1;
    let caps = &grid.caps;
    let last = ends.x[1].map_or([0.0, caps[n].0], |x| [x, x]);
    if last[0] > caps[n].0 * (1.0 + SLACK) {
        return Err(Error::Infeasible(format!(
            "v_end={:?} m/s exceeds the bound {} at the end of the path",
            ends.v[1],
            grid.name(caps[n].1)
        )));
    }
    sets.clear();
    sets.resize(n + 1, [0.0; 2]);
    sets[n] = last;
    for i in (0..n).rev() {
        sets[i] = grid.controllable(&grid.stages[i], caps[i].0, sets[i + 1]).ok_or_else(|| {
            Error::Infeasible(format!(
                "no timing law meets the bounds: from u={:?} the path cannot reach its end at v_end={:?} m/s",
                grid.knots[i].u, ends.v[1]
            ))
        })?;
    }
    let x0 = match ends.x[0] {
        Some(x) if ends.slow_start => x.min(sets[0][1]).min(caps[0].0),
        Some(x) => x,
        None if sets[0][1].is_finite() => sets[0][1],
        None => {
            return Err(Error::Infeasible(
                "the speed at the start is unbounded: set a finite omega_max or a_max".into(),
            ))
        }
    };
    if x0 > caps[0].0 * (1.0 + SLACK) {
        return Err(Error::Infeasible(format!(
            "v_start={:?} m/s exceeds the bound {} at the start of the path",
            ends.v[0],
            grid.name(caps[0].1)
        )));
    }
    if x0 > sets[0][1] * (1.0 + SLACK) + 1e-300 || x0 < sets[0][0] * (1.0 - 1e-9) {
        return Err(Error::Infeasible(format!(
            "v_start={:?} m/s cannot be brought within the bounds in time: the path allows at most {:?} m/s there",
            ends.v[0],
            sets[0][1].sqrt() * grid.knots[0].rates.ds_du
        )));
    }
    // Forward, with the bound at each knot: a velocity cap, else an acceleration row at its
    // limit (the last knot: the last interval's).
    let (mut x, mut active) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    x.push(x0);
    let mut row = None;
    for (i, stage) in grid.stages.iter().enumerate() {
        let next = grid.reach(stage, x[i], sets[i + 1]);
        row = grid.active_row(stage, x[i], next);
        active.push(if x[i] >= caps[i].0 * (1.0 - 1e-6) { caps[i].1 } else { row });
        x.push(next);
    }
    active.push(if x[n] >= caps[n].0 * (1.0 - 1e-6) { caps[n].1 } else { row });
    Ok((x, active))
}

/// The time-optimal timing law of `path` under `robot`, from speed `v_start` to `v_end`
/// [m/s] (≥ 0). At an end where the path's parameterization is at rest (ds/du = 0) the speed
/// must be 0 and the law is free there.
pub fn time_optimal(
    path: &dyn Path,
    robot: &Robot,
    v_start: f64,
    v_end: f64,
    options: OptimalOptions,
) -> Result<TimeOptimal> {
    robot.validate()?;
    positive("v_max", robot.v_max, "m/s")?;
    let constraints = robot_constraints(robot);
    let constraints: Vec<&dyn Constraint> = constraints.iter().map(|c| c.as_ref()).collect();
    time_optimal_under(path, &constraints, v_start, v_end, options)
}

/// The time-optimal timing law of `path` under any set of `constraints` (which must cap the
/// speed somewhere for the law to be finite), from `v_start` to `v_end` [m/s].
pub fn time_optimal_under(
    path: &dyn Path,
    constraints: &[&dyn Constraint],
    v_start: f64,
    v_end: f64,
    options: OptimalOptions,
) -> Result<TimeOptimal> {
    let clock = Instant::now();
    non_negative("v_start", v_start, "m/s")?;
    non_negative("v_end", v_end, "m/s")?;
    count_in("grid", options.grid, 2..=MAX_STEPS, "(intervals)")?;
    positive_or_inf("tolerance", options.tolerance, "fraction of a bound")?;
    let domain = path.domain();
    let ends = Ends {
        x: [
            end_condition(&path.rates(domain.0), v_start, "v_start")?,
            end_condition(&path.rates(domain.1), v_end, "v_end")?,
        ],
        v: [v_start, v_end],
        slow_start: options.slow_start,
    };
    let mut us: Vec<f64> = uniform_knots(domain, options.grid).collect();
    let narrowest = MIN_WIDTH * (domain.1 - domain.0);
    // Graded ends: an end speed at a cap is held over an end interval only as narrow as this.
    let first = (domain.1 - domain.0) / options.grid as f64;
    for k in 1..=END_GRADING {
        let offset = first * (SPLIT as f64).powi(-(k as i32));
        if offset > 2.0 * narrowest {
            us.extend([domain.0 + offset, domain.1 - offset]);
        }
    }
    let breakpoints: Vec<f64> = path.breakpoints().into_iter().filter(|&b| b > domain.0 && b < domain.1).collect();
    // The breakpoints are knots themselves, with a knot between two joints (a law at rest at
    // both must move between them).
    us.retain(|&u| {
        let next = breakpoints.partition_point(|&b| b < u);
        let near = |i: usize| breakpoints.get(i).is_some_and(|&b| (u - b).abs() <= narrowest);
        !(near(next) || next.checked_sub(1).is_some_and(near))
    });
    let joints = joints(path, constraints, &breakpoints);
    us.extend(joints.windows(2).map(|w| 0.5 * (w[0].0 + w[1].0)));
    us.extend(&breakpoints);
    us.sort_by(f64::total_cmp);
    us.dedup_by(|b, a| *b - *a <= narrowest && *b != domain.1);
    let mut grid = Grid::new(path, constraints, &joints, options.hold, us);
    let mut sets = Vec::with_capacity(grid.knots.len());
    let mut refinements = 0;
    loop {
        let (x, active) = solve_grid(&grid, &ends, &mut sets)?;
        let n = grid.knots.len() - 1;
        // Parts per interval: 16 where the active bound switches, as many as bring the active
        // bound's enclosure within the tolerance where it is looser.
        let parts_for = |i: usize| {
            if refinements >= options.rounds || grid.knots[i + 1].u - grid.knots[i].u <= narrowest {
                return 1;
            }
            let loose = [active[i], active[i + 1]]
                .into_iter()
                .flatten()
                .filter(|_| options.hold == Hold::Everywhere)
                .map(|k| grid.looseness(i, k, x[i], x[i + 1]))
                .fold(0.0, f64::max);
            let parts = if active[i] != active[i + 1] { SPLIT } else { 1 };
            parts.max((loose / options.tolerance).ceil().min(SPLIT as f64) as usize)
        };
        let parts: Vec<usize> = (0..n).map(parts_for).collect();
        let added: usize = parts.iter().map(|p| p - 1).sum();
        if added == 0 || n + added > options.max_grid {
            let unenclosed = grid.stages.iter().position(|stage| !stage.enclosed);
            let unenclosed = unenclosed.map(|i| (grid.knots[i].u, grid.knots[i + 1].u));
            let caveat = match (options.hold, unenclosed) {
                (Hold::AtKnots, _) => Some("the bounds were imposed at the knots only (Hold::AtKnots)".to_string()),
                (Hold::Everywhere, Some((a, b))) => Some(format!(
                    "the path gives no enclosure of its derivatives on [{a:?}, {b:?}] (and maybe elsewhere): the \
                     bounds hold at the knots there"
                )),
                (Hold::Everywhere, None) => None,
            };
            let speed = grid.knots.iter().zip(&x).map(|(k, x)| k.rates.ds_du * x.max(0.0).sqrt()).collect();
            let active = active.iter().map(|&k| grid.name(k)).collect();
            let law = PhaseProfile::from_squared_rates(grid.knots.iter().map(|k| k.u).collect(), x)?;
            return Ok(TimeOptimal { law, active, speed, caveat, refinements, elapsed: clock.elapsed() });
        }
        grid = grid.refine(&parts);
        refinements += 1;
    }
}
