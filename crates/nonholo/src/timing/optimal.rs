//! Time-optimal timing law of a path under velocity and acceleration bounds.
//!
//! With x = u̇² and the path's ds/du = σ, dθ/du = θ′, every bound of the unicycle is linear in
//! (ü, x): V² = σ²x, ω² = θ′²x, wheel speeds (σ ± bθ′/2)²x (velocity caps on x), and
//! a = σ′x + σü, ω̇ = θ″x + θ′ü (acceleration rows). On a grid with x linear in u between
//! knots (ü constant on each interval), the reachability analysis of TOPP-RA (Pham & Pham
//! 2018, "A new approach to time-optimal path parameterization based on reachability
//! analysis") gives the optimum: a backward pass computes the controllable set K_i of x at
//! each knot by a two-variable linear program, a forward pass takes the largest ü that stays
//! controllable. The bounds hold exactly at every knot (the last one too). The passes are implicit in ü (the row
//! is imposed where it acts), which keeps them stable at inflection points, where the ω̇ bound
//! is stiff. The grid is refined locally where the active bound
//! switches (a switch inside an interval costs O(Δu²) of time) and where a bound is broken at
//! an interval's midpoint by more than the tolerance.

use std::time::{Duration, Instant};

use crate::error::{count_in, non_negative, positive, positive_or_inf, Error, Result, MAX_STEPS};
use crate::path::{Path, PathRates};
use crate::quadrature::uniform_knots;
use crate::robot::Robot;
use crate::timing::PhaseProfile;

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

/// Intervals narrower than this fraction of the domain are not split further.
const MIN_WIDTH: f64 = 1e-9;
/// Parts an interval is split into when refined.
const SPLIT: usize = 16;

/// Options of [`time_optimal`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalOptions {
    /// Number of uniform grid intervals before refinement, ≥ 2.
    pub grid: usize,
    /// Largest excess of a bound allowed between knots (0.01: within 1 %), checked at each
    /// interval's midpoint and far end; intervals beyond it are split. `f64::INFINITY`
    /// switches this refinement off.
    pub between_tolerance: f64,
    /// Rounds of splitting the intervals where the active bound switches (0: none).
    pub switch_rounds: usize,
    /// Largest number of grid intervals the refinement may reach.
    pub max_grid: usize,
    /// `v_start` is the speed the robot has, and the law may start slower: where the bounds do
    /// not allow `v_start` at the start of the path, the law starts at the fastest speed they
    /// allow there (replanning in motion, the tracker brakes to it) instead of failing.
    pub slow_start: bool,
}

impl Default for OptimalOptions {
    fn default() -> Self {
        OptimalOptions { grid: 1000, between_tolerance: 0.01, switch_rounds: 1, max_grid: 1_000_000, slow_start: false }
    }
}

/// A time-optimal timing law and how it was found.
#[derive(Debug, Clone)]
pub struct TimeOptimal {
    /// The timing law (a phase-plane profile on the final grid).
    pub law: PhaseProfile,
    /// The bound active at each knot.
    pub active: Vec<ActiveBound>,
    /// Largest ratio |value|/bound between knots (at interval midpoints and far ends); `None`
    /// when not checked (`between_tolerance` infinite).
    pub between_ratio: Option<f64>,
    /// Rounds of local grid refinement.
    pub refinements: usize,
    /// Wall time of the computation.
    pub elapsed: Duration,
}

/// An interval [lo, hi] of x = u̇².
type Interval = [f64; 2];

/// A grid knot: parameter, path derivatives, velocity cap on x and the bound that sets it.
#[derive(Clone, Copy)]
struct Knot {
    u: f64,
    rates: PathRates,
    cap: f64,
    cap_bound: ActiveBound,
}

/// Appends the knots at `us` to `knots`.
fn push_knots(knots: &mut Vec<Knot>, path: &dyn Path, us: impl Iterator<Item = f64>, caps: &VelocityCaps) {
    let us: Vec<f64> = us.collect();
    let mut rates = Vec::with_capacity(us.len());
    path.extend_rates(&us, &mut rates);
    knots.extend(us.into_iter().zip(rates).map(|(u, rates)| {
        let (cap, cap_bound) = caps.at(&rates);
        Knot { u, rates, cap, cap_bound }
    }));
}

/// The acceleration rows of an interval [a, b] of width Δu in discrete form. With ü constant,
/// x_b = x_a + 2Δu·ü, and a row |α·ü + β·x| ≤ bound (α, β = σ, σ′ for a; θ′, θ″ for ω̇)
/// becomes c·x_b = e·x_a ± 2Δu·bound, that is x_b ∈ [g·x_a − R, g·x_a + R]. Rows 0 and 1 are
/// knot a's (acceleration, turn acceleration); an end interval (N = 4) also carries b's as
/// rows 2 and 3: the last because no interval follows its end, the first because at a rest
/// end (σ = 0) a's rows do not bound ü. A row that does not involve x_b (c = 0) caps x_a; a
/// row with no bound is vacuous (g = 1, R = ∞).
#[derive(Clone, Copy)]
struct Stage<const N: usize> {
    gain: [f64; N],
    inv_gain: [f64; N],
    span: [f64; N],
    /// x_a ≤ this, from the cap, the rows with c = 0, and each pair of rows together.
    x_max: f64,
}

impl<const N: usize> Stage<N> {
    #[inline(always)]
    fn new(a: &Knot, b: &Knot, robot: &Robot) -> Self {
        let step = 2.0 * (b.u - a.u);
        let mut stage = Stage { gain: [1.0; N], inv_gain: [1.0; N], span: [f64::INFINITY; N], x_max: a.cap };
        let bounds = [robot.a_max * step, robot.omega_dot_max * step];
        let (ra, rb) = (&a.rates, &b.rates);
        let rows = [
            (ra.ds_du, ra.d2s_du2, rb.ds_du, rb.d2s_du2),
            (ra.dtheta_du, ra.d2theta_du2, rb.dtheta_du, rb.d2theta_du2),
        ];
        for (k, (alpha_a, beta_a, alpha_b, beta_b)) in rows.into_iter().enumerate() {
            // a: α_a·(x_b − x_a) + β_a·2Δu·x_a; b: α_b·(x_b − x_a) + β_b·2Δu·x_b.
            stage.set_row(k, alpha_a, alpha_a - beta_a * step, bounds[k]);
            if N == 4 {
                stage.set_row(k + 2, alpha_b + beta_b * step, alpha_b, bounds[k]);
            }
        }
        // Two rows' ranges of x_b overlap where |g_j − g_k|·x_a ≤ R_j + R_k.
        for j in 0..N {
            for k in j + 1..N {
                let gap = (stage.gain[j] - stage.gain[k]).abs();
                let overlap = (stage.span[j] + stage.span[k]) / gap;
                if overlap < stage.x_max {
                    stage.x_max = overlap;
                }
            }
        }
        stage
    }

    /// Sets row k to c·x_b = e·x_a ± bound (`bound` = 2Δu times the bound; none if infinite).
    #[inline(always)]
    fn set_row(&mut self, k: usize, c: f64, e: f64, bound: f64) {
        if !bound.is_finite() {
            return;
        }
        if c == 0.0 {
            if e != 0.0 {
                self.x_max = self.x_max.min(bound / e.abs());
            }
            return;
        }
        let inv_c = 1.0 / c;
        (self.gain[k], self.inv_gain[k], self.span[k]) = (e * inv_c, c / e, bound * inv_c.abs());
    }

    /// The x at knot a from which some ü keeps every row and reaches `next` at knot b: the
    /// linear program in (x_a, x_b), per row x_a ∈ [(next_lo − R)/g, (next_hi + R)/g].
    #[inline(always)]
    fn controllable(&self, next: Interval) -> Option<Interval> {
        let (mut low, mut high) = (0.0, self.x_max);
        for k in 0..N {
            let inv_gain = self.inv_gain[k];
            let (mut lo, mut hi) = ((next[0] - self.span[k]) * inv_gain, (next[1] + self.span[k]) * inv_gain);
            if inv_gain < 0.0 {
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

    /// The largest x_b that every row allows from x_a, within `next`.
    #[inline(always)]
    fn reach(&self, x: f64, next: Interval) -> f64 {
        let mut best = next[1];
        for k in 0..N {
            let top = self.gain[k] * x + self.span[k];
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

    /// The acceleration row among `rows` at its bound from x_a to x_b, or none.
    fn active_row(&self, x_a: f64, x_b: f64, rows: std::ops::Range<usize>) -> ActiveBound {
        const KINDS: [ActiveBound; 2] = [ActiveBound::Acceleration, ActiveBound::TurnAcceleration];
        rows.into_iter()
            .find(|&k| (x_b - self.gain[k] * x_a).abs() >= (1.0 - 1e-6) * self.span[k])
            .map_or(ActiveBound::None, |k| KINDS[k % 2])
    }
}

/// The velocity bounds per unit of u̇: a point's cap on x is 1/max((σ/v_max)², (θ′/ω_max)²,
/// ((|σ| + b|θ′|/2)/(r·w_max))²).
#[derive(Clone, Copy)]
struct VelocityCaps {
    per_speed: f64,
    per_turn: f64,
    /// The wheel's ratio per |σ| and per |θ′| (zero without a drive limit).
    per_wheel: [f64; 2],
}

impl VelocityCaps {
    fn new(robot: &Robot) -> Self {
        let per_wheel = robot.drive.map_or([0.0; 2], |d| {
            let per_speed = 1.0 / (d.wheel_speed_max() * d.wheel_radius());
            [per_speed, 0.5 * d.track_width() * per_speed]
        });
        VelocityCaps { per_speed: 1.0 / robot.v_max, per_turn: 1.0 / robot.omega_max, per_wheel }
    }

    /// The cap on x at a path point, and the bound that sets it.
    fn at(&self, p: &PathRates) -> (f64, ActiveBound) {
        let (speed, turn) = (p.ds_du.abs(), p.dtheta_du.abs());
        let wheel = self.per_wheel[0] * speed + self.per_wheel[1] * turn;
        let (speed, turn) = (speed * self.per_speed, turn * self.per_turn);
        let (mut ratio, mut bound) =
            if turn > speed { (turn, ActiveBound::TurnRate) } else { (speed, ActiveBound::Speed) };
        if wheel > ratio {
            (ratio, bound) = (wheel, ActiveBound::WheelSpeed);
        }
        if ratio == 0.0 {
            bound = ActiveBound::None;
        }
        (1.0 / (ratio * ratio), bound)
    }
}

/// The largest ratio |value|/bound at a point with x = u̇² and ü, and its bound.
fn worst_ratio(p: &PathRates, x: f64, accel: f64, robot: &Robot) -> (f64, ActiveBound) {
    let rate = x.max(0.0).sqrt();
    let wheel = robot.drive.map_or(0.0, |d| {
        let [l, r] = d.wheel_speeds(p.ds_du * rate, p.dtheta_du * rate);
        l.abs().max(r.abs()) / d.wheel_speed_max()
    });
    [
        ((p.ds_du * rate).abs() / robot.v_max, ActiveBound::Speed),
        ((p.dtheta_du * rate).abs() / robot.omega_max, ActiveBound::TurnRate),
        (wheel, ActiveBound::WheelSpeed),
        ((p.d2s_du2 * x + p.ds_du * accel).abs() / robot.a_max, ActiveBound::Acceleration),
        ((p.d2theta_du2 * x + p.dtheta_du * accel).abs() / robot.omega_dot_max, ActiveBound::TurnAcceleration),
    ]
    .into_iter()
    .fold((0.0, ActiveBound::None), |m, c| if c.0 > m.0 { c } else { m })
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

/// The optimal x_k on one grid and the bound active at each knot: backward pass of
/// controllable sets, forward greedy pass.
fn solve_grid(
    knots: &[Knot],
    robot: &Robot,
    ends: [Option<f64>; 2],
    v_ends: [f64; 2],
    slow_start: bool,
    sets: &mut Vec<Interval>,
) -> Result<(Vec<f64>, Vec<ActiveBound>)> {
    let n = knots.len() - 1;
    let last = ends[1].map_or([0.0, knots[n].cap], |x| [x, x]);
    if last[0] > knots[n].cap * (1.0 + 1e-12) {
        let bound = knots[n].cap_bound.name();
        return Err(Error::Infeasible(format!(
            "v_end={:?} m/s exceeds the bound {bound} at the end of the path",
            v_ends[1]
        )));
    }
    sets.clear();
    sets.resize(n + 1, [0.0; 2]);
    sets[n] = last;
    // Backward pass; the interior stages are kept, last first, for the forward pass.
    let unreachable = |i: usize| {
        Error::Infeasible(format!(
            "no timing law meets the bounds: from u={:?} the path cannot reach its end at v_end={:?} m/s",
            knots[i].u, v_ends[1]
        ))
    };
    let last_stage = Stage::<4>::new(&knots[n - 1], &knots[n], robot);
    sets[n - 1] = last_stage.controllable(sets[n]).ok_or_else(|| unreachable(n - 1))?;
    let mut interior = Vec::with_capacity(n - 2);
    for i in (1..n - 1).rev() {
        let stage = Stage::<2>::new(&knots[i], &knots[i + 1], robot);
        sets[i] = stage.controllable(sets[i + 1]).ok_or_else(|| unreachable(i))?;
        interior.push(stage);
    }
    let first_stage = Stage::<4>::new(&knots[0], &knots[1], robot);
    sets[0] = first_stage.controllable(sets[1]).ok_or_else(|| unreachable(0))?;
    let x0 = match ends[0] {
        Some(x) if slow_start => x.min(sets[0][1]).min(knots[0].cap),
        Some(x) => x,
        None if sets[0][1].is_finite() => sets[0][1],
        None => {
            return Err(Error::Infeasible(
                "the speed at the start is unbounded: set a finite omega_max or a_max".into(),
            ))
        }
    };
    if x0 > knots[0].cap * (1.0 + 1e-12) {
        let bound = knots[0].cap_bound.name();
        return Err(Error::Infeasible(format!(
            "v_start={:?} m/s exceeds the bound {bound} at the start of the path",
            v_ends[0]
        )));
    }
    if x0 > sets[0][1] * (1.0 + 1e-9) + 1e-300 || x0 < sets[0][0] * (1.0 - 1e-9) {
        return Err(Error::Infeasible(format!(
            "v_start={:?} m/s cannot be brought within the bounds in time: the path allows at most {:?} m/s there",
            v_ends[0],
            sets[0][1].sqrt() * knots[0].rates.ds_du
        )));
    }
    // Forward, with the bound at each knot: a velocity cap, else an acceleration row at its
    // limit (the last knot: the far rows of the last interval).
    let (mut x, mut active) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    let bound_at = |i: usize, x: f64, row| if x >= knots[i].cap * (1.0 - 1e-6) { knots[i].cap_bound } else { row };
    x.push(x0);
    let mut advance = |i: usize, x_a: f64, next: f64, row| {
        active.push(bound_at(i, x_a, row));
        x.push(next);
        next
    };
    let next = first_stage.reach(x0, sets[1]);
    let mut xi = advance(0, x0, next, first_stage.active_row(x0, next, 0..2));
    for (i, stage) in (1..n - 1).zip(interior.iter().rev()) {
        let next = stage.reach(xi, sets[i + 1]);
        xi = advance(i, xi, next, stage.active_row(xi, next, 0..2));
    }
    let next = last_stage.reach(xi, sets[n]);
    advance(n - 1, xi, next, last_stage.active_row(xi, next, 0..2));
    active.push(bound_at(n, next, last_stage.active_row(xi, next, 2..4)));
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
    let clock = Instant::now();
    robot.validate()?;
    positive("v_max", robot.v_max, "m/s")?;
    non_negative("v_start", v_start, "m/s")?;
    non_negative("v_end", v_end, "m/s")?;
    count_in("grid", options.grid, 2..=MAX_STEPS, "(intervals)")?;
    positive_or_inf("between_tolerance", options.between_tolerance, "")?;
    let domain = path.domain();
    let ends = [
        end_condition(&path.rates(domain.0), v_start, "v_start")?,
        end_condition(&path.rates(domain.1), v_end, "v_end")?,
    ];
    let check_between = options.between_tolerance.is_finite();
    let caps = VelocityCaps::new(robot);
    let mut knots = Vec::with_capacity(options.grid + 1);
    push_knots(&mut knots, path, uniform_knots(domain, options.grid), &caps);
    let midpoint = |a: &Knot, b: &Knot| path.rates(0.5 * (a.u + b.u));
    let mut mids: Vec<PathRates> =
        if check_between { knots.windows(2).map(|w| midpoint(&w[0], &w[1])).collect() } else { Vec::new() };
    let mut sets = Vec::with_capacity(knots.len());
    let mut refinements = 0;
    loop {
        let (x, active) = solve_grid(&knots, robot, ends, [v_start, v_end], options.slow_start, &mut sets)?;
        let n = knots.len() - 1;
        // Between knots: at each interval's midpoint and at its far end, with its own ü.
        let between: Vec<f64> = if check_between {
            (0..n)
                .map(|i| {
                    let accel = (x[i + 1] - x[i]) / (2.0 * (knots[i + 1].u - knots[i].u));
                    let mid = worst_ratio(&mids[i], 0.5 * (x[i] + x[i + 1]), accel, robot).0;
                    mid.max(worst_ratio(&knots[i + 1].rates, x[i + 1], accel, robot).0)
                })
                .collect()
        } else {
            Vec::new()
        };
        let narrowest = MIN_WIDTH * (domain.1 - domain.0);
        let refining = check_between || refinements < options.switch_rounds;
        let split: Vec<bool> = (0..if refining { n } else { 0 })
            .map(|i| {
                knots[i + 1].u - knots[i].u > narrowest
                    && ((check_between && between[i] > 1.0 + options.between_tolerance)
                        || (refinements < options.switch_rounds && active[i] != active[i + 1]))
            })
            .collect();
        let added = split.iter().filter(|&&s| s).count() * (SPLIT - 1);
        if added == 0 || n + added > options.max_grid {
            let between_ratio = check_between.then(|| between.iter().copied().fold(0.0, f64::max));
            let law = PhaseProfile::from_squared_rates(knots.iter().map(|k| k.u).collect(), x)?;
            return Ok(TimeOptimal { law, active, between_ratio, refinements, elapsed: clock.elapsed() });
        }
        let (mut new_knots, mut new_mids) = (Vec::with_capacity(n + added + 1), Vec::with_capacity(n + added));
        for i in 0..n {
            let (a, b) = (knots[i], knots[i + 1]);
            let start = new_knots.len();
            new_knots.push(a);
            if !split[i] {
                if check_between {
                    new_mids.push(mids[i]);
                }
                continue;
            }
            let inside = (1..SPLIT).map(|k| a.u + (b.u - a.u) * k as f64 / SPLIT as f64);
            push_knots(&mut new_knots, path, inside, &caps);
            if check_between {
                let pieces: Vec<Knot> = new_knots[start..].iter().copied().chain([b]).collect();
                new_mids.extend(pieces.windows(2).map(|w| midpoint(&w[0], &w[1])));
            }
        }
        new_knots.push(knots[n]);
        knots = new_knots;
        mids = new_mids;
        refinements += 1;
    }
}
