//! Linear time-varying model predictive control: over a horizon of N control periods, the
//! error dynamics linearized along the reference ([`super::lqr::error_dynamics`]),
//! e_{k+1} = A_k e_k + B_k δu_k, and the quadratic program min Σ eᵀQe + δuᵀRδu subject to the
//! robot's |V| ≤ v_max, |ω| ≤ omega_max and rate bounds |ΔV| ≤ a_max·dt, |Δω| ≤ omega_dot_max·dt
//! (each where finite); the first input is applied (receding horizon).
//!
//! With `nonlinear`, the model is the error's nonlinear dynamics itself: each tick makes one
//! Gauss–Newton step of the nonlinear program (real-time iteration, Diehl, Bock & Schlöder
//! 2005), linearized at the previous tick's plan shifted by the time elapsed, rather than at the
//! reference; far from the reference (a large heading error) the linearization there is poor.
//!
//! The QP is sparse, not condensed: the errors are variables beside the inputs and the
//! dynamics are equality constraints, so that the cost is diagonal and the KKT matrix banded,
//! its size linear in N. Clarabel (Goulart & Chen 2024, an interior-point solver) factorises
//! it with a fixed symbolic pattern; each tick writes the new A_k, B_k and bounds into the
//! solver's data in place (P and q never change).
//!
//! On a robot's computer a tick has a budget: the solver stops at `max_iterations` or after
//! `time_limit` seconds. A tick whose QP is not solved (capped, out of time, infeasible)
//! applies the last solved plan's input for that time, shifted by the steps elapsed since it was
//! made (the reference's inputs once that plan is used up), within the robot; its
//! [`Controller::solver`] says so, with the status and the iterations.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, ZeroConeT};

use super::lqr::{error_step, tracking_error};
use super::{gain, reference_at, Controller, Reference, SolverStatus, SolverTick};
use crate::error::{count_in, positive, positive_or_inf, Error, Result};
use crate::model::ExtendedState;
use crate::robot::Robot;

/// The longest horizon \[control periods\].
pub const MAX_HORIZON: usize = 1000;

/// Settings of the MPC tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSettings {
    /// Horizon N in 1..=[`MAX_HORIZON`] [control periods].
    pub horizon: usize,
    /// Prediction step \[s\]; the rate bounds hold per step. Best equal to the period the
    /// tracker runs at (the navigator keeps this, longer, step for a longer preview).
    pub period: f64,
    /// Q diagonal on (e_x \[m\], e_y \[m\], e_θ \[rad\]).
    pub q: [f64; 3],
    /// R diagonal on (δV, δω).
    pub r: [f64; 2],
    /// Whether to predict with the nonlinear error dynamics (real-time iteration) instead of
    /// their linearization along the reference.
    pub nonlinear: bool,
    /// Interior-point iterations a tick may take, at least 1 (about 12 solve a tick at horizon
    /// 20; at most 22 did on the tests' robots with bounds from 0.01 to 1e6).
    pub max_iterations: usize,
    /// Time a tick's QP may take \[s\] (infinite: no limit). A finite limit makes a run depend
    /// on the machine it runs on.
    pub time_limit: f64,
}

impl Default for MpcSettings {
    fn default() -> Self {
        MpcSettings {
            horizon: 10,
            period: 0.05,
            q: [10.0, 10.0, 1.0],
            r: [0.1, 0.1],
            nonlinear: false,
            max_iterations: 100,
            time_limit: f64::INFINITY,
        }
    }
}

/// Variables per step: δu_k (2), then e_{k+1} (3).
const STRIDE: usize = 5;

/// Column of input i of step k.
fn input_col(k: usize, i: usize) -> usize {
    STRIDE * k + i
}

/// Column of component j of the error e_k, k ≥ 1.
fn error_col(k: usize, j: usize) -> usize {
    STRIDE * (k - 1) + 2 + j
}

/// Where each tick's entries of the constraint matrix sit among its CSC values (`None` for an
/// entry the error dynamics never make nonzero).
struct Slots {
    /// −A_k (k ≥ 1), row-major 3×3, in the dynamics rows of step k.
    a: Vec<[Option<usize>; 9]>,
    /// −B_k, row-major 3×2.
    b: Vec<[Option<usize>; 6]>,
}

/// The MPC tracker.
pub struct MpcTracker {
    reference: Reference,
    settings: MpcSettings,
    robot: Robot,
    solver: DefaultSolver<f64>,
    slots: Slots,
    /// The constraint matrix's values (CSC order) and the right-hand side, written each tick.
    a_values: Vec<f64>,
    rhs: Vec<f64>,
    /// The previous command and its time [s].
    previous: Option<(f64, [f64; 2])>,
    /// The last solved plan (δu_k, e_{k+1}) and its time [s]: the nonlinear prediction is
    /// linearized there, and a tick whose QP is not solved applies it.
    solved_time: Option<f64>,
    solved: Vec<[f64; 5]>,
    /// The last tick's QP.
    tick: Option<SolverTick>,
}

/// The constraint matrix: its triplets (row, col, value) in CSC order, and where the entries
/// of each step's −A_k, −B_k are; inequality rows follow the 3N dynamics rows. Only the entries
/// that the error dynamics can make nonzero are stored (fewer entries, less fill-in).
fn constraint_matrix(n: usize, limit: [bool; 2], rate: [bool; 2]) -> (CscMatrix<f64>, Slots, usize) {
    let (_, a_pattern, b_pattern) = error_step(1.0, 1.0, 1.0, [0.5; 3], [0.5; 2]);
    // (row, col, value, tag): tag 1 + 9k + 3i + j for A_k[i][j], 1 + 9n + 6k + 2i + j for B_k.
    let mut triplets: Vec<(usize, usize, f64, usize)> = Vec::new();
    for k in 0..n {
        for i in 0..3 {
            triplets.push((3 * k + i, error_col(k + 1, i), 1.0, 0));
            for j in (0..2).filter(|&j| b_pattern[(i, j)] != 0.0) {
                triplets.push((3 * k + i, input_col(k, j), 0.0, 1 + 9 * n + 6 * k + 2 * i + j));
            }
            if k > 0 {
                for j in (0..3).filter(|&j| a_pattern[(i, j)] != 0.0) {
                    triplets.push((3 * k + i, error_col(k, j), 0.0, 1 + 9 * k + 3 * i + j));
                }
            }
        }
    }
    let mut row = 3 * n;
    for k in 0..n {
        for i in 0..2 {
            for sign in [1.0, -1.0].into_iter().filter(|_| limit[i]) {
                triplets.push((row, input_col(k, i), sign, 0));
                row += 1;
            }
            for sign in [1.0, -1.0].into_iter().filter(|_| rate[i]) {
                triplets.push((row, input_col(k, i), sign, 0));
                if k > 0 {
                    triplets.push((row, input_col(k - 1, i), -sign, 0));
                }
                row += 1;
            }
        }
    }
    triplets.sort_by_key(|&(r, c, _, _)| (c, r));
    let mut slots = Slots { a: vec![[None; 9]; n], b: vec![[None; 6]; n] };
    for (position, &(_, _, _, tag)) in triplets.iter().enumerate() {
        match tag {
            0 => {}
            t if t <= 9 * n => slots.a[(t - 1) / 9][(t - 1) % 9] = Some(position),
            t => slots.b[(t - 1 - 9 * n) / 6][(t - 1 - 9 * n) % 6] = Some(position),
        }
    }
    let cols = STRIDE * n;
    let mut colptr = vec![0; cols + 1];
    for &(_, c, _, _) in &triplets {
        colptr[c + 1] += 1;
    }
    for c in 0..cols {
        colptr[c + 1] += colptr[c];
    }
    let rowval = triplets.iter().map(|t| t.0).collect();
    let nzval = triplets.iter().map(|t| t.2).collect();
    (CscMatrix::new(row, cols, colptr, rowval, nzval), slots, row)
}

impl MpcTracker {
    /// An MPC tracker of `reference` for `robot`, whose bounds on V, ω and their rates it plans
    /// within.
    pub fn new(reference: Reference, settings: MpcSettings, robot: Robot) -> Result<Self> {
        count_in("horizon", settings.horizon, 1..=MAX_HORIZON, "[control periods]")?;
        positive("period", settings.period, "s")?;
        count_in("max_iterations", settings.max_iterations, 1.., "[iterations]")?;
        positive_or_inf("time_limit", settings.time_limit, "s")?;
        for (i, &q) in settings.q.iter().enumerate() {
            gain(&format!("q[{i}]"), q)?;
        }
        for (i, &r) in settings.r.iter().enumerate() {
            gain(&format!("r[{i}]"), r)?;
        }
        robot.validate()?;
        let n = settings.horizon;
        let limit = [robot.v_max.is_finite(), robot.omega_max.is_finite()];
        let rate = [robot.a_max.is_finite(), robot.omega_dot_max.is_finite()];
        let (a, slots, rows) = constraint_matrix(n, limit, rate);
        let cols = STRIDE * n;
        let weights: Vec<f64> = (0..cols)
            .map(|c| if c % STRIDE < 2 { settings.r[c % STRIDE] } else { settings.q[c % STRIDE - 2] })
            .collect();
        let p = CscMatrix::new(cols, cols, (0..=cols).collect(), (0..cols).collect(), weights);
        // Tighter than Clarabel's default gap (1e-8), which leaves the plan's flat directions
        // a few 1e-6 from the optimum; it costs one or two more iterations. Without iterative
        // refinement of each KKT solve (40 % of a tick's instructions): the interior-point
        // iterations correct the residual themselves, and the plan stays within 1e-8 of the
        // condensed problem's solution (tests/mpc.rs checks 1e-6).
        let solver_settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .tol_gap_abs(1e-11)
            .tol_gap_rel(1e-11)
            .iterative_refinement_enable(false)
            .max_iter(u32::try_from(settings.max_iterations).unwrap_or(u32::MAX))
            .time_limit(settings.time_limit)
            .build()
            .map_err(|e| Error::Infeasible(format!("MPC solver settings: {e}")))?;
        let a_values = a.nzval.clone();
        let rhs = vec![0.0; rows];
        let cones = [ZeroConeT(3 * n), NonnegativeConeT(rows - 3 * n)];
        let solver = DefaultSolver::new(&p, &vec![0.0; cols], &a, &rhs, &cones, solver_settings)
            .map_err(|e| Error::Infeasible(format!("MPC solver: {e}")))?;
        Ok(MpcTracker {
            reference,
            settings,
            robot,
            solver,
            slots,
            a_values,
            rhs,
            previous: None,
            solved_time: None,
            solved: vec![[0.0; 5]; n],
            tick: None,
        })
    }

    /// Step k of the last solved plan seen from time t: shifted by the steps elapsed since it
    /// was made, `None` once the shift passes its end or without a plan.
    fn planned(&self, t: f64, k: usize) -> Option<[f64; 5]> {
        let shift = ((t - self.solved_time?) / self.settings.period).round().max(0.0) as usize;
        (shift < self.solved.len()).then(|| self.solved[(k + shift).min(self.solved.len() - 1)])
    }

    /// The point the prediction is linearized at for step k, (e_k, δu_k): zero (the
    /// reference) for the linear model; for the nonlinear one, the last solved plan seen from t
    /// (its last step repeated), from the measured error e0.
    fn linearization(&self, t: f64, k: usize, e0: &nalgebra::Vector3<f64>) -> ([f64; 3], [f64; 2]) {
        let planned = |j: usize| self.planned(t, j).filter(|_| self.settings.nonlinear);
        let Some(step) = planned(k) else {
            return ([0.0; 3], [0.0; 2]);
        };
        let e = match k.checked_sub(1).and_then(planned) {
            Some(before) => [before[2], before[3], before[4]],
            None => [e0[0], e0[1], e0[2]],
        };
        (e, [step[0], step[1]])
    }

    /// Writes the QP for the error e0 at time t, the first command at most the rates times
    /// `elapsed` \[s\] from `previous`, the later ones the rates times the step.
    fn build(&mut self, t: f64, e0: &nalgebra::Vector3<f64>, previous: [f64; 2], elapsed: f64) {
        let s = self.settings;
        let (n, dt) = (s.horizon, s.period);
        let robot = self.robot;
        let limit = [robot.v_max, robot.omega_max];
        let mut row = 3 * n;
        let mut before = previous;
        for k in 0..n {
            let r = reference_at(self.reference.as_ref(), t + k as f64 * dt);
            // e_{k+1} ≈ next + A (e_k − ē_k) + B (δu_k − δū_k) at the linearization point.
            let (e_bar, du_bar) = self.linearization(t, k, e0);
            let (next, a, b) = error_step(r.v, r.omega, dt, e_bar, du_bar);
            let offset = next - a * nalgebra::Vector3::from(e_bar) - b * nalgebra::Vector2::from(du_bar);
            for i in 0..3 {
                for j in 0..2 {
                    if let Some(slot) = self.slots.b[k][2 * i + j] {
                        self.a_values[slot] = -b[(i, j)];
                    }
                }
                for j in (0..3).filter(|_| k > 0) {
                    if let Some(slot) = self.slots.a[k][3 * i + j] {
                        self.a_values[slot] = -a[(i, j)];
                    }
                }
                // e_1 = A_0 e0 + B_0 δu_0 + offset: the known part on the right.
                self.rhs[3 * k + i] = offset[i] + if k == 0 { (a * e0)[i] } else { 0.0 };
            }
            // Bounds on u_k = u_d + δu_k, then the finite rate bounds against u_{k−1}.
            let ud = [r.v, r.omega];
            let step = if k == 0 { elapsed } else { dt };
            let rate = [robot.a_max * step, robot.omega_dot_max * step];
            for i in 0..2 {
                for sign in [1.0, -1.0].into_iter().filter(|_| limit[i].is_finite()) {
                    self.rhs[row] = limit[i] - sign * ud[i];
                    row += 1;
                }
                // ±(u_k − u_{k−1}) ≤ rate, u_k − u_{k−1} = (ud_k + δu_k) − (ud_{k−1} + δu_{k−1}).
                for sign in [1.0, -1.0].into_iter().filter(|_| rate[i].is_finite()) {
                    self.rhs[row] = rate[i] - sign * (ud[i] - before[i]);
                    row += 1;
                }
            }
            before = ud;
        }
    }

    /// The last solved plan (empty before one; [`Controller::solver`] says whether the last
    /// tick solved it): per step k of the horizon, the input deviation δu_k (δV, δω) and the
    /// predicted error e_{k+1} (e_x, e_y, e_θ) it leads to.
    pub fn plan(&self) -> &[[f64; 5]] {
        if self.solved_time.is_some() {
            &self.solved
        } else {
            &[]
        }
    }
}

impl Controller for MpcTracker {
    fn command(&mut self, t: f64, state: &ExtendedState) -> [f64; 2] {
        let s = reference_at(self.reference.as_ref(), t);
        let e0 = tracking_error(&s, state);
        // The rate bound of the first command is over the time since the previous one (the
        // control period, which may differ from the prediction step).
        let (previous, elapsed) = match self.previous {
            Some((t0, command)) if t > t0 => (command, t - t0),
            _ => ([state[3], s.omega], self.settings.period),
        };
        self.build(t, &e0, previous, elapsed);
        let updated = self.solver.update_A(&self.a_values).is_ok() && self.solver.update_b(&self.rhs).is_ok();
        let tick = if updated {
            self.solver.solve();
            SolverTick { status: self.solver.solution.status, iterations: self.solver.solution.iterations as usize }
        } else {
            SolverTick { status: SolverStatus::Unsolved, iterations: 0 }
        };
        self.tick = Some(tick);
        if tick.solved() {
            for (step, x) in self.solved.iter_mut().zip(self.solver.solution.x.chunks_exact(STRIDE)) {
                step.copy_from_slice(x);
            }
            self.solved_time = Some(t);
        }
        let du = self.planned(t, 0).map_or([0.0; 2], |step| [step[0], step[1]]);
        let command = [s.v + du[0], s.omega + du[1]];
        // Exactly within the robot (the solver meets the constraints to its tolerance only).
        let command = self.robot.limit(command, previous, elapsed);
        self.previous = Some((t, command));
        command
    }

    fn reset(&mut self) {
        self.previous = None;
        self.solved_time = None;
        self.tick = None;
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn solver(&self) -> Option<SolverTick> {
        self.tick
    }
}
