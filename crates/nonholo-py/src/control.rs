//! Controllers: the trackers, the posture regulator, track-then-park, and controllers
//! written in Python.

use std::sync::{Arc, Mutex, MutexGuard};

use nonholo::control;
use numpy::IntoPyArray;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::MutexExt;

use crate::convert::{
    count, finite_array, fixed, invalid, pose, real, rows, slice, state4, to_py, ArrayPair, Q_LAYOUT, R_LAYOUT,
};
use crate::model::Robot;
use crate::trajectory::Trajectory;

/// A native controller. Built by the functions below; `take` moves it into a composite
/// (the switch), after which this handle is empty.
#[pyclass(module = "nonholo._core")]
pub struct Controller {
    pub inner: Mutex<Option<Box<dyn control::Controller>>>,
}

impl Controller {
    pub fn wrap(controller: impl control::Controller + 'static) -> Controller {
        Controller { inner: Mutex::new(Some(Box::new(controller))) }
    }

    /// The controller, locked; a thread that waits for it releases the GIL meanwhile (the
    /// holder may be a `simulate` running without the GIL).
    pub fn lock<'a>(&'a self, py: Python<'_>) -> PyResult<MutexGuard<'a, Option<Box<dyn control::Controller>>>> {
        self.inner
            .lock_py_attached(py)
            .map_err(|_| PyRuntimeError::new_err("the controller is unusable: a call on it panicked; build a new one"))
    }

    pub fn take(&self, py: Python<'_>) -> PyResult<Box<dyn control::Controller>> {
        self.lock(py)?.take().ok_or_else(moved)
    }

    pub fn with<R>(&self, py: Python<'_>, f: impl FnOnce(&mut dyn control::Controller) -> R) -> PyResult<R> {
        let mut guard = self.lock(py)?;
        Ok(f(guard.as_mut().ok_or_else(moved)?.as_mut()))
    }
}

/// The error of a handle whose controller was moved into a composite (the switch).
pub fn moved() -> PyErr {
    invalid("this controller was moved into another controller; build a new one".into())
}

#[pymethods]
impl Controller {
    /// The command (V [m/s], ω [rad/s]) at time t \[s\] for the measured (x, y, θ, V), a
    /// tuple, list or float64 array.
    fn command(&self, py: Python<'_>, t: &Bound<'_, PyAny>, state: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
        let t = real(|| "t".into(), t)?;
        let state = state4(state)?;
        let [v, omega] = self.with(py, |c| c.command(t, &state))?;
        Ok((v, omega))
    }

    /// The commands at the times `ts` \[s\] (n,) for the states (n, 4), in order, as n calls of
    /// `command` would give them: array (n, 2).
    fn command_many<'py>(
        &self,
        py: Python<'py>,
        ts: numpy::PyReadonlyArray1<'py, f64>,
        states: numpy::PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let times = slice(&ts, "ts")?;
        let states = states.as_array();
        if states.shape() != [times.len(), 4] {
            let shape = states.shape();
            return Err(invalid(format!(
                "states has shape ({}, {}), expected ({}, 4): one [x, y, theta, v] per time",
                shape[0],
                shape[1],
                times.len()
            )));
        }
        finite_array("ts", &ts.as_array())?;
        finite_array("states", &states)?;
        let states: Vec<[f64; 4]> = states.rows().into_iter().map(|r| [r[0], r[1], r[2], r[3]]).collect();
        let commands: Vec<f64> = self.with(py, |controller| {
            py.detach(|| times.iter().zip(&states).flat_map(|(&t, state)| controller.command(t, state)).collect())
        })?;
        Ok(rows(py, 2, commands))
    }

    /// The law at (t, state) before the robot's saturation of the command: (V, ω), or (a, ω)
    /// for the flatness tracker; None for a controller whose command depends on its earlier ones.
    fn law(&self, py: Python<'_>, t: &Bound<'_, PyAny>, state: &Bound<'_, PyAny>) -> PyResult<Option<(f64, f64)>> {
        let t = real(|| "t".into(), t)?;
        let state = state4(state)?;
        Ok(self.with(py, |c| c.law(t, &state))?.map(|[v, omega]| (v, omega)))
    }

    /// Forgets the controller's internal state.
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        self.with(py, |c| c.reset())
    }

    /// The robot it was built for.
    #[getter]
    fn robot(&self, py: Python<'_>) -> PyResult<Robot> {
        self.with(py, |c| Robot { inner: *c.robot() })
    }

    /// Its phase: 'track', 'park' or 'align'.
    #[getter]
    fn mode(&self, py: Python<'_>) -> PyResult<&'static str> {
        self.with(py, |c| c.mode().name())
    }

    /// What the optimization behind the last command did (the MPC's QP), or None.
    #[getter]
    fn solver(&self, py: Python<'_>) -> PyResult<Option<SolverTick>> {
        self.with(py, |c| c.solver().map(|inner| SolverTick { inner }))
    }
}

/// One tick of a controller's optimization: how it ended and its iterations.
#[pyclass(module = "nonholo._core", frozen)]
pub struct SolverTick {
    inner: control::SolverTick,
}

#[pymethods]
impl SolverTick {
    /// How it ended: 'Solved', or why not ('MaxIterations', 'MaxTime', 'Infeasible', ...).
    #[getter]
    fn status(&self) -> String {
        self.inner.status.to_string()
    }

    /// Its interior-point iterations.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }

    /// Whether it solved the problem to tolerance.
    #[getter]
    fn solved(&self) -> bool {
        self.inner.solved()
    }

    fn __repr__(&self) -> String {
        format!("SolverTick(status={:?}, iterations={})", self.inner.status.to_string(), self.inner.iterations)
    }
}

fn reference_of(reference: &Trajectory) -> Arc<dyn nonholo::Trajectory> {
    reference.inner.clone()
}

/// Flatness-based dynamic feedback linearization tracker.
#[pyfunction]
#[pyo3(signature = (reference, robot, *, kpx, kdx, kpy, kdy))]
pub fn flatness_tracker(
    reference: &Trajectory,
    robot: &Robot,
    kpx: f64,
    kdx: f64,
    kpy: f64,
    kdy: f64,
) -> PyResult<Controller> {
    let gains = control::FlatnessGains { kpx, kdx, kpy, kdy };
    Ok(Controller::wrap(control::FlatnessTracker::new(reference_of(reference), gains, robot.inner).map_err(to_py)?))
}

/// The core's default settings of each controller, by kind: {kind: {setting: value}}.
#[pyfunction]
pub fn controller_defaults(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    use pyo3::types::PyDict;
    let all = PyDict::new(py);
    let (f, p, l) =
        (control::FlatnessGains::default(), control::PursuitSettings::default(), control::LqrWeights::default());
    let (k, m, a) =
        (control::KanayamaGains::default(), control::MpcSettings::default(), control::AicardiGains::default());
    let table = |pairs: &[(&str, f64)]| -> PyResult<Bound<'_, PyDict>> {
        let dict = PyDict::new(py);
        for &(name, value) in pairs {
            dict.set_item(name, value)?;
        }
        Ok(dict)
    };
    all.set_item("flatness", table(&[("kpx", f.kpx), ("kdx", f.kdx), ("kpy", f.kpy), ("kdy", f.kdy)])?)?;
    all.set_item(
        "pure_pursuit",
        table(&[("lookahead", p.lookahead), ("lookahead_time", p.lookahead_time), ("kv", p.kv)])?,
    )?;
    let lqr = table(&[("period", l.period)])?;
    lqr.set_item("q", l.q.to_vec())?;
    lqr.set_item("r", l.r.to_vec())?;
    all.set_item("lqr", lqr)?;
    all.set_item("kanayama", table(&[("kx", k.kx), ("ky", k.ky), ("ktheta", k.ktheta)])?)?;
    let mpc = table(&[("period", m.period)])?;
    mpc.set_item("horizon", m.horizon)?;
    mpc.set_item("q", m.q.to_vec())?;
    mpc.set_item("r", m.r.to_vec())?;
    mpc.set_item("nonlinear", m.nonlinear)?;
    mpc.set_item("max_iterations", m.max_iterations)?;
    mpc.set_item("time_limit", m.time_limit)?;
    all.set_item("mpc", mpc)?;
    all.set_item("posture", table(&[("k1", a.k1), ("k2", a.k2), ("k3", a.k3)])?)?;
    Ok(all)
}

/// (kp, kd) for damping ratio ζ and natural frequency ω_n [rad/s].
#[pyfunction]
#[pyo3(signature = (*, zeta, omega_n))]
pub fn flatness_gains_from_damping(zeta: f64, omega_n: f64) -> PyResult<(f64, f64)> {
    let g = control::FlatnessGains::from_damping(zeta, omega_n).map_err(to_py)?;
    Ok((g.kpx, g.kdx))
}

/// Pure pursuit with a lookahead distance \[m\] and time \[s\].
#[pyfunction]
#[pyo3(signature = (reference, robot, *, lookahead, lookahead_time, kv))]
pub fn pure_pursuit(
    reference: &Trajectory,
    robot: &Robot,
    lookahead: f64,
    lookahead_time: f64,
    kv: f64,
) -> PyResult<Controller> {
    let settings = control::PursuitSettings { lookahead, lookahead_time, kv };
    Ok(Controller::wrap(control::PurePursuit::new(reference_of(reference), settings, robot.inner).map_err(to_py)?))
}

/// Time-varying LQR on the linearized error dynamics.
#[pyfunction]
#[pyo3(signature = (reference, robot, *, q, r, period))]
pub fn lqr_tracker(
    reference: &Trajectory,
    robot: &Robot,
    q: Vec<f64>,
    r: Vec<f64>,
    period: f64,
) -> PyResult<Controller> {
    let (q, r) = (fixed("q", q, Q_LAYOUT)?, fixed("r", r, R_LAYOUT)?);
    let weights = control::LqrWeights { q, r, period };
    Ok(Controller::wrap(control::LqrTracker::new(reference_of(reference), weights, robot.inner).map_err(to_py)?))
}

/// Kanayama et al. (1990) nonlinear tracking law.
#[pyfunction]
#[pyo3(signature = (reference, robot, *, kx, ky, ktheta))]
pub fn kanayama_tracker(reference: &Trajectory, robot: &Robot, kx: f64, ky: f64, ktheta: f64) -> PyResult<Controller> {
    let gains = control::KanayamaGains { kx, ky, ktheta };
    Ok(Controller::wrap(control::KanayamaTracker::new(reference_of(reference), gains, robot.inner).map_err(to_py)?))
}

/// Model predictive control by a stage-wise interior point, within the robot's bounds: linear
/// time-varying, or nonlinear by real-time iteration; each tick within `max_iterations` and
/// `time_limit` [s].
#[pyfunction]
#[pyo3(signature = (reference, robot, *, horizon, period, q, r, nonlinear, max_iterations, time_limit))]
#[allow(clippy::too_many_arguments)]
pub fn mpc_tracker(
    reference: &Trajectory,
    robot: &Robot,
    horizon: &Bound<'_, PyAny>,
    period: f64,
    q: Vec<f64>,
    r: Vec<f64>,
    nonlinear: bool,
    max_iterations: &Bound<'_, PyAny>,
    time_limit: f64,
) -> PyResult<Controller> {
    let horizon = count("horizon", horizon)?;
    let max_iterations = count("max_iterations", max_iterations)?;
    let (q, r) = (fixed("q", q, Q_LAYOUT)?, fixed("r", r, R_LAYOUT)?);
    let settings = control::MpcSettings { horizon, period, q, r, nonlinear, max_iterations, time_limit };
    Ok(Controller::wrap(control::MpcTracker::new(reference_of(reference), settings, robot.inner).map_err(to_py)?))
}

/// Aicardi et al. (1995) posture regulator to goal [x, y, θ].
#[pyfunction]
#[pyo3(signature = (goal, robot, *, k1, k2, k3))]
pub fn posture_regulator(goal: Vec<f64>, robot: &Robot, k1: f64, k2: f64, k3: f64) -> PyResult<Controller> {
    let gains = control::AicardiGains { k1, k2, k3 };
    Ok(Controller::wrap(control::PostureRegulator::new(pose(goal, "goal")?, gains, robot.inner).map_err(to_py)?))
}

/// The Aicardi Lyapunov function ½ρ² + ½(α² + k3δ²) and the polar coordinates (ρ, α, δ) of
/// states (n, ≥3) with respect to goal.
#[pyfunction]
#[pyo3(signature = (goal, states, *, k1, k2, k3))]
pub fn posture_lyapunov<'py>(
    py: Python<'py>,
    goal: Vec<f64>,
    states: numpy::PyReadonlyArray2<'py, f64>,
    k1: f64,
    k2: f64,
    k3: f64,
) -> PyResult<ArrayPair<'py>> {
    let goal = pose(goal, "goal")?;
    let gains = control::AicardiGains { k1, k2, k3 };
    let regulator = control::PostureRegulator::new(goal, gains, nonholo::Robot::default()).map_err(to_py)?;
    let states = states.as_array();
    if states.ncols() < 3 {
        return Err(invalid(format!("states has shape {:?}, expected (n, 3) or (n, 4)", states.shape())));
    }
    if let Some(((i, j), v)) = states.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(invalid(format!("states[{i}, {j}]={v:?} must be finite")));
    }
    let mut values = Vec::with_capacity(states.nrows());
    let mut coordinates = Vec::with_capacity(3 * states.nrows());
    let frame = nonholo::Frame::new(goal);
    for row in states.rows() {
        let state = [row[0], row[1], row[2], 0.0];
        values.push(regulator.lyapunov(&state));
        coordinates.extend(control::posture::polar(&state, &frame));
    }
    Ok((values.into_pyarray(py), rows(py, 3, coordinates)))
}

/// Track, then park: hands over from `tracker` (moved in) to the Aicardi regulator to
/// `park_goal` for the tracker's robot; parked within `tolerance` (position \[m\], heading \[rad\]).
#[pyfunction]
#[pyo3(signature = (tracker, park_goal, *, k1, k2, k3, reference_end, handover_time, handover_radius, tolerance))]
#[allow(clippy::too_many_arguments)]
pub fn track_then_park(
    py: Python<'_>,
    tracker: &Controller,
    park_goal: Vec<f64>,
    k1: f64,
    k2: f64,
    k3: f64,
    reference_end: f64,
    handover_time: f64,
    handover_radius: f64,
    tolerance: Vec<f64>,
) -> PyResult<Controller> {
    let tolerance = fixed("tolerance", tolerance, "[position, heading]")?;
    let goal = pose(park_goal, "goal")?;
    let tracker = tracker.take(py)?;
    let park =
        control::PostureRegulator::new(goal, control::AicardiGains { k1, k2, k3 }, *tracker.robot()).map_err(to_py)?;
    let switch = control::TrackThenPark::new(tracker, park, reference_end, handover_time, handover_radius, tolerance)
        .map_err(to_py)?;
    Ok(Controller::wrap(switch))
}

/// A controller written in Python: any object with `command(t, state) -> (v, omega)` and
/// `reset()`. A Python exception stops the run and is raised again.
pub struct PythonController {
    pub object: Py<PyAny>,
    pub robot: nonholo::Robot,
    pub error: Option<PyErr>,
}

impl control::Controller for PythonController {
    fn command(&mut self, t: f64, state: &[f64; 4]) -> [f64; 2] {
        if self.error.is_some() {
            return [f64::NAN; 2];
        }
        Python::attach(|py| {
            let result = self.object.call_method1(py, "command", (t, (state[0], state[1], state[2], state[3]))).and_then(
                |r| {
                    r.extract::<(f64, f64)>(py).map_err(|_| {
                        let shown = r.bind(py).repr().map_or_else(|_| "?".to_owned(), |s| s.to_string());
                        let shown: String = shown.chars().take(60).collect();
                        invalid(format!(
                            "command(t, state) of the Python controller returned {shown}; it must return two numbers (v, omega)"
                        ))
                    })
                },
            );
            match result {
                Ok((v, omega)) => [v, omega],
                Err(e) => {
                    self.error = Some(e);
                    [f64::NAN; 2]
                }
            }
        })
    }

    fn robot(&self) -> &nonholo::Robot {
        &self.robot
    }

    fn reset(&mut self) {
        if self.error.is_none() {
            if let Err(e) = Python::attach(|py| self.object.call_method0(py, "reset").map(|_| ())) {
                self.error = Some(e);
            }
        }
    }
}
