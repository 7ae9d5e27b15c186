//! The MPC's quadratic program over its horizon, solved stage by stage: a primal–dual interior
//! point (Mehrotra's predictor–corrector, Nocedal & Wright 2006, §16.6) whose Newton steps are
//! Riccati recursions along the horizon (Rao, Wright & Rawlings 1998), so that an iteration
//! costs O(N) small matrix products and a solve allocates nothing.
//!
//! Over N stages, with x_k ∈ R³, u_k ∈ R², Q and R diagonal and positive:
//!
//! min Σ_{k<N} u_kᵀ R u_k + Σ_{1≤k≤N} x_kᵀ Q x_k
//! s.t. x_{k+1} = A_k x_k + B_k u_k + c_k (x_0 given),
//!      lo_k ≤ u_k ≤ hi_k and dlo_k ≤ u_k − u_{k−1} ≤ dhi_k (u_{−1} = 0), each bound where finite.
//!
//! The states follow the inputs through the dynamics at every iterate, so each Newton step is
//! an unconstrained LQ problem in the input steps, the barrier's curvature added to R; the
//! rate bounds couple consecutive inputs, so the recursion's state is (x_k, u_{k−1}).

use std::fmt;
use std::time::Instant;

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Matrix3x2, Vector2, Vector3};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverStatus {
    /// Solved to tolerance.
    Solved,
    /// Stopped at the iteration cap before reaching tolerance.
    MaxIterations,
    /// Stopped at the time limit before reaching tolerance.
    MaxTime,
    /// The bounds admit no inputs (the rates cannot bring an input within its bounds in time).
    Infeasible,
    /// The iterates stopped being finite.
    NumericalError,
}

impl fmt::Display for SolverStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SolverTick {
    /// How it ended.
    pub status: SolverStatus,
    /// Its interior-point iterations.
    pub iterations: usize,
}

impl SolverTick {
    /// Whether it solved the problem to tolerance.
    pub fn solved(&self) -> bool {
        self.status == SolverStatus::Solved
    }

    /// Whether a period whose optimization was `tick` (None: it ran none) failed: not solved to
    /// tolerance (stopped by its budget, infeasible or numerically lost).
    pub fn failed(tick: Option<SolverTick>) -> bool {
        tick.is_some_and(|tick| !tick.solved())
    }
}

/// Stage k's data: its dynamics and the bounds on its inputs, each `[lower, upper]` per input
/// (infinite where there is none).
#[derive(Debug, Clone, Copy, Default)]
pub struct Stage {
    /// A_k, B_k and c_k of x_{k+1} = A_k x_k + B_k u_k + c_k.
    pub a: Matrix3<f64>,
    pub b: Matrix3x2<f64>,
    pub c: Vector3<f64>,
    /// lo_k, hi_k per input.
    pub bounds: [[f64; 2]; 2],
    /// dlo_k, dhi_k per input, on u_k − u_{k−1}.
    pub rates: [[f64; 2]; 2],
}

/// Rows per stage: for input i, rows 4i..4i+4 are u ≤ hi, −u ≤ −lo, u − u_prev ≤ dhi and
/// −(u − u_prev) ≤ −dlo.
const ROWS: usize = 8;

/// Relative tolerances on the primal residual, on the dual residual (whose rounding floor,
/// through the adjoint, is about 1e-10 of its terms) and on the duality gap: a gap of 1e-10
/// leaves the plan's flattest directions some 1e-6 from the optimum.
const PRIMAL_TOLERANCE: f64 = 1e-10;
const DUAL_TOLERANCE: f64 = 1e-9;
const GAP_TOLERANCE: f64 = 1e-12;

/// Step to the boundary kept by the iterates.
const STEP_BACK: f64 = 0.99;

/// One stage's iterate and the Riccati recursion's factors. A row without a bound is inert:
/// its coefficients and multiplier 0, its slack and bound 1, so that it adds nothing anywhere.
#[derive(Debug, Clone, Copy, Default)]
struct Work {
    u: Vector2<f64>,
    /// x_{k+1}.
    x: Vector3<f64>,
    /// Each row's coefficients on u_i and u_prev,i, its bound (1 where inert) and whether it
    /// has one (1 or 0).
    cu: [f64; ROWS],
    cp: [f64; ROWS],
    bound: [f64; ROWS],
    active: [f64; ROWS],
    s: [f64; ROWS],
    lambda: [f64; ROWS],
    /// 1/s and 1/λ (1 where inert) at the iterate.
    inv_s: [f64; ROWS],
    inv_lambda: [f64; ROWS],
    /// The primal residual g(w) + s − b, and the complementarity's right side.
    residual: [f64; ROWS],
    target: [f64; ROWS],
    /// Newton steps.
    du: Vector2<f64>,
    dx: Vector3<f64>,
    ds: [f64; ROWS],
    dlambda: [f64; ROWS],
    /// Factors: H_uu⁻¹, H_ux, the rate rows' curvature per input, the feedback on (x, u_prev)
    /// and the feedforward.
    huu_inv: Matrix2<f64>,
    hux: Matrix2x3<f64>,
    sigma_rate: Vector2<f64>,
    kx: Matrix2x3<f64>,
    kp: Matrix2<f64>,
    kff: Vector2<f64>,
}

/// The QP of a horizon, its workspace sized once.
pub struct StageQp {
    q: Matrix3<f64>,
    r: Matrix2<f64>,
    pub stages: Vec<Stage>,
    work: Vec<Work>,
    /// Rows with a bound.
    rows: usize,
}

/// How far an iterate is from optimal.
struct Measure {
    /// The duality gap sᵀλ.
    gap: f64,
    /// Whether the iterate is optimal to the tolerances.
    converged: bool,
}

impl StageQp {
    /// A QP of `horizon` stages with the cost's diagonals `q` (states) and `r` (inputs).
    pub fn new(horizon: usize, q: [f64; 3], r: [f64; 2]) -> Self {
        StageQp {
            q: Matrix3::from_diagonal(&Vector3::from(q)) * 2.0,
            r: Matrix2::from_diagonal(&Vector2::from(r)) * 2.0,
            stages: vec![Stage::default(); horizon],
            work: vec![Work::default(); horizon],
            rows: 0,
        }
    }

    /// The last solve's iterate per stage, its solution once solved: (u_k, x_{k+1}), the
    /// states those inputs lead to.
    pub fn solution(&self) -> impl Iterator<Item = (Vector2<f64>, Vector3<f64>)> + '_ {
        self.work.iter().map(|w| (w.u, w.x))
    }

    /// Solves from x_0 = `x0` within `max_iterations` and `time_limit` \[s\].
    pub fn solve(&mut self, x0: &Vector3<f64>, max_iterations: usize, time_limit: f64) -> SolverTick {
        let start = Instant::now();
        let tick = |status, iterations| SolverTick { status, iterations };
        if !self.feasible() {
            return tick(SolverStatus::Infeasible, 0);
        }
        self.initialize(x0);
        for iteration in 0..=max_iterations {
            let Measure { gap, converged } = self.measure();
            if !gap.is_finite() {
                return tick(SolverStatus::NumericalError, iteration);
            }
            if converged {
                return tick(SolverStatus::Solved, iteration);
            }
            if iteration == max_iterations {
                break;
            }
            if time_limit.is_finite() && start.elapsed().as_secs_f64() > time_limit {
                return tick(SolverStatus::MaxTime, iteration);
            }
            let mu = if self.rows > 0 { gap / self.rows as f64 } else { 0.0 };
            self.factor();
            // Predictor: the affine step to s∘λ = 0.
            for w in &mut self.work {
                for j in 0..ROWS {
                    w.target[j] = w.s[j] * w.lambda[j];
                }
            }
            self.newton_step();
            let alpha = self.step_to_boundary().min(1.0);
            let mut predicted = 0.0;
            for w in &self.work {
                for j in 0..ROWS {
                    predicted += (w.s[j] + alpha * w.ds[j]) * (w.lambda[j] + alpha * w.dlambda[j]);
                }
            }
            let sigma = if gap > 0.0 { (predicted / gap).clamp(0.0, 1.0).powi(3) } else { 0.0 };
            // Corrector: towards σμ, with the predictor's second-order term.
            for w in &mut self.work {
                for j in 0..ROWS {
                    w.target[j] = w.s[j] * w.lambda[j] + w.ds[j] * w.dlambda[j] - w.active[j] * sigma * mu;
                }
            }
            self.newton_step();
            let alpha = (STEP_BACK * self.step_to_boundary()).min(1.0);
            for w in &mut self.work {
                w.u += alpha * w.du;
                w.x += alpha * w.dx;
                for j in 0..ROWS {
                    w.s[j] += alpha * w.ds[j];
                    w.lambda[j] += alpha * w.dlambda[j];
                }
            }
        }
        tick(SolverStatus::MaxIterations, max_iterations)
    }

    /// Whether each input can meet its bounds at every stage: the interval it can reach,
    /// carried through the rates from u_{−1} = 0, never empties.
    fn feasible(&self) -> bool {
        (0..2).all(|i| {
            let mut reach = [0.0, 0.0];
            self.stages.iter().all(|stage| {
                let [lo, hi] = stage.bounds[i];
                let [dlo, dhi] = stage.rates[i];
                reach = [(reach[0] + dlo).max(lo), (reach[1] + dhi).min(hi)];
                reach[0] <= reach[1]
            })
        })
    }

    /// The inputs at zero, the states they lead to, each slack its row's distance to the
    /// bound (at least a quarter of its pair's width) and each multiplier 1.
    fn initialize(&mut self, x0: &Vector3<f64>) {
        let mut x = *x0;
        self.rows = 0;
        for (stage, w) in self.stages.iter().zip(&mut self.work) {
            w.u = Vector2::zeros();
            x = stage.a * x + stage.c;
            w.x = x;
            for i in 0..2 {
                let [lo, hi] = stage.bounds[i];
                let [dlo, dhi] = stage.rates[i];
                let rows = [
                    (hi, hi - lo, 1.0, 0.0),
                    (-lo, hi - lo, -1.0, 0.0),
                    (dhi, dhi - dlo, 1.0, -1.0),
                    (-dlo, dhi - dlo, -1.0, 1.0),
                ];
                for (j, (bound, width, cu, cp)) in rows.into_iter().enumerate() {
                    let row = 4 * i + j;
                    if bound.is_finite() {
                        // At u = 0 every row's value is 0: its distance to the bound is the bound.
                        (w.cu[row], w.cp[row], w.bound[row], w.active[row]) = (cu, cp, bound, 1.0);
                        (w.s[row], w.lambda[row]) = (bound.max(0.25 * width), 1.0);
                        self.rows += 1;
                    } else {
                        (w.cu[row], w.cp[row], w.bound[row], w.active[row]) = (0.0, 0.0, 1.0, 0.0);
                        (w.s[row], w.lambda[row]) = (1.0, 0.0);
                    }
                }
            }
        }
    }

    /// Writes the primal residuals and measures the iterate: the bounds met, the Lagrangian's
    /// gradient in the inputs (through the dynamics, by the adjoint) zero and the gap closed,
    /// each relative to the size of its terms.
    fn measure(&mut self) -> Measure {
        let n = self.work.len();
        let (mut gap, mut primal, mut bounds) = (0.0, 0.0f64, 0.0f64);
        let (mut dual, mut scale, mut cost) = (0.0f64, 0.0f64, 0.0);
        // The adjoint of the states, backward: ψ_N = 2Q x_N, ψ_k = 2Q x_k + A_kᵀ ψ_{k+1}.
        let mut psi = Vector3::zeros();
        // Σ over stage k + 1's rate rows of their coefficient on u_prev times λ.
        let mut later = Vector2::zeros();
        for k in (0..n).rev() {
            let previous = if k > 0 { self.work[k - 1].u } else { Vector2::zeros() };
            let w = &mut self.work[k];
            let qx = self.q * w.x;
            psi = qx + if k + 1 < n { self.stages[k + 1].a.transpose() * psi } else { Vector3::zeros() };
            let ru = self.r * w.u;
            let mut gradient = ru + self.stages[k].b.transpose() * psi + later;
            let (mut multipliers, mut own) = (0.0f64, Vector2::zeros());
            for j in 0..ROWS {
                let i = j / 4;
                w.residual[j] = w.cu[j] * w.u[i] + w.cp[j] * previous[i] + w.s[j] - w.bound[j];
                gap += w.s[j] * w.lambda[j];
                primal = larger(primal, w.residual[j].abs());
                bounds = larger(bounds, w.active[j] * w.bound[j].abs());
                gradient[i] += w.cu[j] * w.lambda[j];
                own[i] += w.cp[j] * w.lambda[j];
                multipliers = larger(multipliers, w.lambda[j]);
            }
            later = own;
            dual = larger(dual, gradient.amax());
            scale = larger(larger(scale, ru.amax()), larger(psi.amax(), multipliers));
            cost += 0.5 * (w.u.dot(&ru) + w.x.dot(&qx));
        }
        let converged = primal <= PRIMAL_TOLERANCE * (1.0 + bounds)
            && dual <= DUAL_TOLERANCE * (1.0 + scale)
            && gap <= GAP_TOLERANCE * (1.0 + cost.abs());
        // A NaN anywhere reaches the cost (the inputs and states) or the gap (the slacks and
        // multipliers).
        Measure { gap: if cost.is_finite() { gap } else { f64::NAN }, converged }
    }

    /// The Riccati recursion's matrices for the barrier's curvature Σ = λ/s: backward from
    /// the terminal cost, the feedback of each stage's input step on (x_k, u_{k−1}).
    fn factor(&mut self) {
        let (q, r) = (self.q, self.r);
        // The step's cost-to-go at stage k + 1 on (x, u_prev): blocks xx, xp, pp.
        let (mut pxx, mut pxp, mut ppp) = (q, Matrix3x2::zeros(), Matrix2::zeros());
        for k in (0..self.work.len()).rev() {
            let stage = &self.stages[k];
            let w = &mut self.work[k];
            let (mut sigma_box, mut sigma_rate) = (Vector2::zeros(), Vector2::zeros());
            for j in 0..ROWS {
                w.inv_s[j] = 1.0 / w.s[j];
                // 1 − active first: λ + 1 − 1 would round a small λ to 0.
                w.inv_lambda[j] = 1.0 / (w.lambda[j] + (1.0 - w.active[j]));
                let sigma = w.lambda[j] * w.inv_s[j];
                if j % 4 < 2 {
                    sigma_box[j / 4] += sigma;
                } else {
                    sigma_rate[j / 4] += sigma;
                }
            }
            let bt_pxx = stage.b.transpose() * pxx;
            let bt_pxp = stage.b.transpose() * pxp;
            let huu = r
                + Matrix2::from_diagonal(&(sigma_box + sigma_rate))
                + bt_pxx * stage.b
                + bt_pxp
                + bt_pxp.transpose()
                + ppp;
            w.hux = (bt_pxx + pxp.transpose()) * stage.a;
            w.huu_inv = huu.try_inverse().unwrap_or_else(|| Matrix2::from_element(f64::NAN));
            w.sigma_rate = sigma_rate;
            w.kx = -w.huu_inv * w.hux;
            // H_up = −diag(σ_rate).
            w.kp = w.huu_inv * Matrix2::from_diagonal(&sigma_rate);
            if k > 0 {
                pxx = q + stage.a.transpose() * pxx * stage.a + w.hux.transpose() * w.kx;
                pxx = 0.5 * (pxx + pxx.transpose());
                pxp = w.hux.transpose() * w.kp;
                ppp = Matrix2::from_diagonal(&sigma_rate) - Matrix2::from_diagonal(&sigma_rate) * w.kp;
                ppp = 0.5 * (ppp + ppp.transpose());
            }
        }
    }

    /// The Newton step towards s∘λ = `target` from the factored recursion: the LQ problem's
    /// linear terms backward, the steps forward, then the slacks' and multipliers'.
    fn newton_step(&mut self) {
        let n = self.work.len();
        let (q, r) = (self.q, self.r);
        let (mut px, mut pp) = (q * self.work[n - 1].x, Vector2::zeros());
        for k in (0..n).rev() {
            let stage = &self.stages[k];
            let w = &self.work[k];
            let (mut ru, mut qp) = (r * w.u, Vector2::zeros());
            for j in 0..ROWS {
                // ν = λ + (λ r_p − target)/s: the multiplier the step's linear term sees.
                let nu = w.lambda[j] + (w.lambda[j] * w.residual[j] - w.target[j]) * w.inv_s[j];
                ru[j / 4] += w.cu[j] * nu;
                qp[j / 4] += w.cp[j] * nu;
            }
            let hu = ru + stage.b.transpose() * px + pp;
            let kff = -w.huu_inv * hu;
            if k > 0 {
                let qx = q * self.work[k - 1].x;
                px = qx + stage.a.transpose() * px + w.hux.transpose() * kff;
                pp = qp - w.sigma_rate.component_mul(&kff);
            }
            self.work[k].kff = kff;
        }
        let (mut dx, mut dp) = (Vector3::zeros(), Vector2::zeros());
        for k in 0..n {
            let stage = &self.stages[k];
            let w = &mut self.work[k];
            w.du = w.kx * dx + w.kp * dp + w.kff;
            for j in 0..ROWS {
                let i = j / 4;
                w.ds[j] = -w.residual[j] - (w.cu[j] * w.du[i] + w.cp[j] * dp[i]);
                w.dlambda[j] = -(w.target[j] + w.lambda[j] * w.ds[j]) * w.inv_s[j];
            }
            dx = stage.a * dx + stage.b * w.du;
            dp = w.du;
            w.dx = dx;
        }
    }

    /// The longest step that keeps every slack and multiplier ≥ 0: 1/max(−Δs/s, −Δλ/λ) over
    /// the rows (an inert row's steps are 0), infinite where none decreases.
    fn step_to_boundary(&self) -> f64 {
        let mut shrink = 0.0f64;
        for w in &self.work {
            for j in 0..ROWS {
                shrink = larger(larger(shrink, -w.ds[j] * w.inv_s[j]), -w.dlambda[j] * w.inv_lambda[j]);
            }
        }
        1.0 / shrink
    }
}

/// The larger of `a` and `b` in one instruction (`f64::max` spends more on NaNs; a NaN in the
/// iterate shows in the sums that [`StageQp::measure`] checks).
fn larger(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}
