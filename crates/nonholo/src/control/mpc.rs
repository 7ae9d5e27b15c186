//! Linear time-varying model predictive control: over a horizon of N control periods, the
//! error dynamics linearized along the reference ([`super::lqr::error_dynamics`]) predict
//! e_1..e_N from the input deviations δu_0..δu_{N−1}; the condensed quadratic program
//! min Σ eᵀQe + δuᵀRδu subject to the robot's |V| ≤ v_max, |ω| ≤ omega_max and rate bounds
//! |ΔV| ≤ a_max·dt, |Δω| ≤ omega_dot_max·dt (each where finite) is solved by Clarabel (Goulart & Chen 2024,
//! an interior-point solver), and the first input is applied (receding horizon).
//!
//! The solver and its matrices are built once; each tick fills the condensed problem in
//! preallocated matrices and updates the solver's data in place. Clarabel is an
//! interior-point method and has no warm start; the data update is what is reused.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX};

use super::lqr::{error_dynamics, tracking_error};
use super::{gain, reference_at, Controller, Reference};
use crate::error::{count_in, positive, Error, Result};
use crate::model::ExtendedState;
use crate::robot::Robot;

/// The longest horizon \[control periods\]: the condensed QP is dense (its matrices grow as
/// N², tens of MB at the limit) and is solved at every tick.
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
}

impl Default for MpcSettings {
    fn default() -> Self {
        MpcSettings { horizon: 10, period: 0.05, q: [10.0, 10.0, 1.0], r: [0.1, 0.1] }
    }
}

/// The MPC tracker.
pub struct MpcTracker {
    reference: Reference,
    settings: MpcSettings,
    robot: Robot,
    solver: DefaultSolver<f64>,
    /// Scratch of the condensed problem, reused every tick.
    hessian: DMatrix<f64>,
    gradient: DVector<f64>,
    constraints: DMatrix<f64>,
    bounds: Vec<f64>,
    prediction: Vec<Matrix3xX<f64>>,
    /// Q·G_k.
    weighted: Matrix3xX<f64>,
    /// Buffers of the data handed to the solver.
    p_values: Vec<f64>,
    q_values: Vec<f64>,
    a_values: Vec<f64>,
    /// The previous command and its time [s].
    previous: Option<(f64, [f64; 2])>,
    failures: usize,
}

/// Upper triangle of a dense symmetric matrix, every entry stored (fixed sparsity).
fn upper_csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = m.ncols();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(m[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

fn upper_values(m: &DMatrix<f64>, out: &mut Vec<f64>) {
    out.clear();
    for j in 0..m.ncols() {
        out.extend((0..=j).map(|i| m[(i, j)]));
    }
}

fn dense_csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    let (rows, cols) = m.shape();
    let colptr = (0..=cols).map(|j| j * rows).collect();
    let rowval = (0..cols).flat_map(|_| 0..rows).collect();
    CscMatrix::new(rows, cols, colptr, rowval, m.as_slice().to_vec())
}

impl MpcTracker {
    /// An MPC tracker of `reference` for `robot`, whose bounds on V, ω and their rates it plans
    /// within.
    pub fn new(reference: Reference, settings: MpcSettings, robot: Robot) -> Result<Self> {
        count_in("horizon", settings.horizon, 1..=MAX_HORIZON, "[control periods]")?;
        positive("period", settings.period, "s")?;
        for (i, &q) in settings.q.iter().enumerate() {
            gain(&format!("q[{i}]"), q)?;
        }
        for (i, &r) in settings.r.iter().enumerate() {
            gain(&format!("r[{i}]"), r)?;
        }
        robot.validate()?;
        let n = 2 * settings.horizon;
        let finite = [robot.v_max, robot.omega_max, robot.a_max, robot.omega_dot_max];
        let rows = settings.horizon * 2 * finite.iter().filter(|b| b.is_finite()).count();
        let hessian = DMatrix::identity(n, n);
        let constraints = DMatrix::zeros(rows, n);
        let bounds = vec![1.0; rows];
        let solver_settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .build()
            .map_err(|e| Error::Infeasible(format!("MPC solver settings: {e}")))?;
        let solver = DefaultSolver::new(
            &upper_csc(&hessian),
            &vec![0.0; n],
            &dense_csc(&constraints),
            &bounds,
            &[NonnegativeConeT(rows)],
            solver_settings,
        )
        .map_err(|e| Error::Infeasible(format!("MPC solver: {e}")))?;
        Ok(MpcTracker {
            reference,
            settings,
            robot,
            solver,
            hessian,
            gradient: DVector::zeros(n),
            constraints,
            bounds,
            prediction: vec![Matrix3xX::zeros(n); settings.horizon],
            weighted: Matrix3xX::zeros(n),
            p_values: Vec::new(),
            q_values: Vec::new(),
            a_values: Vec::new(),
            previous: None,
            failures: 0,
        })
    }

    /// Fills the condensed QP for the error e0 at time t, the first command at most the rates
    /// times `elapsed` \[s\] from `previous`, the later ones the rates times the step.
    fn build(&mut self, t: f64, e0: &nalgebra::Vector3<f64>, previous: [f64; 2], elapsed: f64) {
        let s = self.settings;
        let (n, dt) = (s.horizon, s.period);
        let q = Matrix3::from_diagonal(&nalgebra::Vector3::from(s.q));
        self.hessian.fill(0.0);
        self.gradient.fill(0.0);
        for k in 0..n {
            self.hessian[(2 * k, 2 * k)] = s.r[0];
            self.hessian[(2 * k + 1, 2 * k + 1)] = s.r[1];
        }
        // e_{k+1} = Φ_{k+1} e0 + G_{k+1} z, built forward.
        let robot = self.robot;
        let limit = [robot.v_max, robot.omega_max];
        let mut row = 0;
        let mut phi = Matrix3::identity();
        for k in 0..n {
            let r = reference_at(self.reference.as_ref(), t + k as f64 * dt);
            let (a, b) = error_dynamics(r.v, r.omega, dt);
            // G_{k+1} = A_k G_k + [0 … B_k … 0], in place.
            let (done, rest) = self.prediction.split_at_mut(k);
            let g = &mut rest[0];
            match done.last() {
                Some(previous) => g.gemm(1.0, &a, previous, 0.0),
                None => g.fill(0.0),
            }
            g.view_mut((0, 2 * k), (3, 2)).copy_from(&b);
            phi = a * phi;
            let free = phi * e0;
            self.weighted.gemm(1.0, &q, g, 0.0);
            self.hessian.gemm_tr(1.0, g, &self.weighted, 1.0);
            self.gradient.gemv_tr(1.0, &self.weighted, &free, 1.0);
            // Bounds on u_k = u_d + δu_k, then the finite rate bounds against u_{k−1}.
            let ud = [r.v, r.omega];
            let step = if k == 0 { elapsed } else { dt };
            let rate = [robot.a_max * step, robot.omega_dot_max * step];
            let before = if k == 0 {
                previous
            } else {
                let p = reference_at(self.reference.as_ref(), t + (k - 1) as f64 * dt);
                [p.v, p.omega]
            };
            for i in 0..2 {
                let col = 2 * k + i;
                for sign in [1.0, -1.0].into_iter().filter(|_| limit[i].is_finite()) {
                    self.constraints.row_mut(row).fill(0.0);
                    self.constraints[(row, col)] = sign;
                    self.bounds[row] = limit[i] - sign * ud[i];
                    row += 1;
                }
                if rate[i].is_finite() {
                    // ±(u_k − u_{k−1}) ≤ rate, u_k − u_{k−1} = (ud_k + δu_k) − (ud_{k−1} + δu_{k−1}).
                    for sign in [1.0, -1.0] {
                        self.constraints.row_mut(row).fill(0.0);
                        self.constraints[(row, col)] = sign;
                        if k > 0 {
                            self.constraints[(row, col - 2)] = -sign;
                        }
                        self.bounds[row] = rate[i] - sign * (ud[i] - before[i]);
                        row += 1;
                    }
                }
            }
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
        upper_values(&self.hessian, &mut self.p_values);
        self.q_values.clear();
        self.q_values.extend_from_slice(self.gradient.as_slice());
        self.a_values.clear();
        self.a_values.extend_from_slice(self.constraints.as_slice());
        let r1 = self.solver.update_P(&self.p_values);
        let r2 = self.solver.update_q(&self.q_values);
        let r3 = self.solver.update_A(&self.a_values);
        let r4 = self.solver.update_b(&self.bounds);
        let updated = r1.is_ok() && r2.is_ok() && r3.is_ok() && r4.is_ok();
        if updated {
            self.solver.solve();
        }
        let solved =
            updated && matches!(self.solver.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
        let command = if solved {
            [s.v + self.solver.solution.x[0], s.omega + self.solver.solution.x[1]]
        } else {
            self.failures += 1;
            [s.v, s.omega]
        };
        // Exactly within the robot (the solver meets the constraints to its tolerance only).
        let command = self.robot.limit(command, previous, elapsed);
        self.previous = Some((t, command));
        command
    }

    fn reset(&mut self) {
        self.previous = None;
        self.failures = 0;
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn failures(&self) -> usize {
        self.failures
    }
}
