//! Controllers: the trackers, the posture regulator, track-then-park, and controllers
//! written in Python.

use std::sync::{Mutex, MutexGuard};

use nonholo::control;
use numpy::IntoPyArray;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::MutexExt;

use nonholo::settings::Settings;
use pyo3::types::PyDict;

use crate::convert::{finite_array, fixed, invalid, pose, real, rows, slice, state4, to_py, ArrayPair};
use crate::model::Robot;
use crate::settings::{fields, values_of, Field};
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

/// A tracker of the core's [`TRACKERS`](control::TRACKERS): its name, law and settings.
#[pyclass(module = "nonholo._core", frozen)]
pub struct TrackerKind {
    inner: &'static control::TrackerKind,
}

#[pymethods]
impl TrackerKind {
    /// Its name in files and on the command line.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.name
    }

    /// The law and its paper.
    #[getter]
    fn summary(&self) -> &'static str {
        self.inner.summary
    }

    /// Its settings.
    #[getter]
    fn fields(&self) -> Vec<Field> {
        fields(self.inner.fields)
    }

    fn __repr__(&self) -> String {
        format!("TrackerKind({:?})", self.inner.name)
    }
}

/// Every tracker by name, in the core's order.
pub fn trackers(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for inner in &control::TRACKERS {
        out.set_item(inner.name, TrackerKind { inner })?;
    }
    Ok(out)
}

/// The parking regulator's gains.
pub fn park_fields() -> Vec<Field> {
    fields(control::AicardiGains::FIELDS)
}

/// The tracker `kind` of `reference` for `robot`, with `settings` by name (the defaults for
/// those left out).
#[pyfunction]
#[pyo3(signature = (kind, reference, robot, settings = None))]
pub fn tracker(
    kind: &str,
    reference: &Trajectory,
    robot: &Robot,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Controller> {
    let kind = control::tracker_kind(kind).map_err(to_py)?;
    let settings = values_of(kind.fields, settings)?;
    let tracker = kind.build(reference.inner.clone(), &settings, robot.inner).map_err(to_py)?;
    Ok(Controller { inner: Mutex::new(Some(tracker)) })
}

/// (kp, kd) for damping ratio ζ and natural frequency ω_n [rad/s].
#[pyfunction]
#[pyo3(signature = (*, zeta, omega_n))]
pub fn flatness_gains_from_damping(zeta: f64, omega_n: f64) -> PyResult<(f64, f64)> {
    let g = control::FlatnessGains::from_damping(zeta, omega_n).map_err(to_py)?;
    Ok((g.kpx, g.kdx))
}

/// The parking gains from a dict (the defaults for those left out).
pub fn park_gains(gains: Option<&Bound<'_, PyDict>>) -> PyResult<control::AicardiGains> {
    Ok(control::AicardiGains::from_values(&values_of(control::AicardiGains::FIELDS, gains)?))
}

/// Aicardi et al. (1995) posture regulator to goal [x, y, θ], its gains by name.
#[pyfunction]
#[pyo3(signature = (goal, robot, gains = None))]
pub fn posture_regulator(goal: Vec<f64>, robot: &Robot, gains: Option<&Bound<'_, PyDict>>) -> PyResult<Controller> {
    let gains = park_gains(gains)?;
    Ok(Controller::wrap(control::PostureRegulator::new(pose(goal, "goal")?, gains, robot.inner).map_err(to_py)?))
}

/// The Aicardi Lyapunov function ½ρ² + ½(α² + k3δ²) and the polar coordinates (ρ, α, δ) of
/// states (n, ≥3) with respect to goal.
#[pyfunction]
#[pyo3(signature = (goal, states, gains = None))]
pub fn posture_lyapunov<'py>(
    py: Python<'py>,
    goal: Vec<f64>,
    states: numpy::PyReadonlyArray2<'py, f64>,
    gains: Option<&Bound<'_, PyDict>>,
) -> PyResult<ArrayPair<'py>> {
    let goal = pose(goal, "goal")?;
    let gains = park_gains(gains)?;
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
#[pyo3(signature = (tracker, park_goal, park, *, reference_end, handover_time, handover_radius, tolerance))]
#[allow(clippy::too_many_arguments)]
pub fn track_then_park(
    py: Python<'_>,
    tracker: &Controller,
    park_goal: Vec<f64>,
    park: Option<&Bound<'_, PyDict>>,
    reference_end: f64,
    handover_time: f64,
    handover_radius: f64,
    tolerance: Vec<f64>,
) -> PyResult<Controller> {
    let tolerance = fixed("tolerance", tolerance, "[position, heading]")?;
    let goal = pose(park_goal, "goal")?;
    let tracker = tracker.take(py)?;
    let park = control::PostureRegulator::new(goal, park_gains(park)?, *tracker.robot()).map_err(to_py)?;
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
