//! Value functions: the state grid, the HJ tubes, the minimum time, and the controllers that
//! follow a value.

use std::sync::Arc;

use nonholo::value;
use numpy::{IntoPyArray, PyArray1, PyArrayDyn, PyReadonlyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::control::Controller;
use crate::convert::{invalid, to_py};
use crate::maps::OccupancyGrid;
use crate::model::Robot;

/// A uniform grid over the state (x, y, θ[, V]), some axes periodic.
#[pyclass(module = "nonholo._core", frozen)]
pub struct StateGrid {
    pub inner: value::StateGrid,
}

#[pymethods]
impl StateGrid {
    #[new]
    #[pyo3(signature = (lo, hi, shape, periodic = vec![2]))]
    fn new(lo: Vec<f64>, hi: Vec<f64>, shape: Vec<usize>, periodic: Vec<usize>) -> PyResult<Self> {
        Ok(StateGrid { inner: value::StateGrid::new(&lo, &hi, &shape, &periodic).map_err(to_py)? })
    }

    #[getter]
    fn lo(&self) -> Vec<f64> {
        self.inner.lo().to_vec()
    }

    #[getter]
    fn hi(&self) -> Vec<f64> {
        self.inner.hi().to_vec()
    }

    #[getter]
    fn shape(&self) -> Vec<usize> {
        self.inner.shape().to_vec()
    }

    #[getter]
    fn periodic(&self) -> Vec<usize> {
        (0..self.inner.ndim()).filter(|&i| self.inner.periodic()[i]).collect()
    }

    #[getter]
    fn spacings(&self) -> Vec<f64> {
        (0..self.inner.ndim()).map(|i| self.inner.spacing(i)).collect()
    }

    /// The coordinates of the points along `axis`.
    fn coordinates<'py>(&self, py: Python<'py>, axis: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if axis >= self.inner.ndim() {
            return Err(invalid(format!("axis={axis} must be in 0..{}", self.inner.ndim())));
        }
        Ok(self.inner.coordinates(axis).into_pyarray(py))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "StateGrid(lo={:?}, hi={:?}, shape={:?}, periodic={:?})",
            self.lo(),
            self.hi(),
            self.shape(),
            self.periodic()
        )
    }
}

/// How a value was solved.
#[pyclass(module = "nonholo._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct SolveReport {
    pub inner: value::Report,
}

#[pymethods]
impl SolveReport {
    #[new]
    fn new(steps: usize, time_step: f64, horizon: f64, residual: f64, converged: bool) -> Self {
        SolveReport { inner: value::Report { steps, time_step, horizon, residual, converged } }
    }

    /// Runge–Kutta steps of a tube, or sweeps of the value iteration.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps
    }

    /// The CFL step of a tube \[s\] (its last may be shorter), or τ of the value iteration.
    #[getter]
    fn time_step(&self) -> f64 {
        self.inner.time_step
    }

    /// The horizon of a tube, or of a minimum time by its level set \[s\]; 0 for value iteration.
    #[getter]
    fn horizon(&self) -> f64 {
        self.inner.horizon
    }

    /// The largest change in the value iteration's last sweep \[s\]; 0 for a tube.
    #[getter]
    fn residual(&self) -> f64 {
        self.inner.residual
    }

    /// Whether it ran to the end: the whole horizon, or a sweep within the tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.converged
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "SolveReport(steps={}, time_step={:?}, horizon={:?}, residual={:?}, converged={})",
            r.steps,
            r.time_step,
            r.horizon,
            r.residual,
            if r.converged { "True" } else { "False" }
        )
    }
}

/// A value on a grid: what it means, the dynamics it was solved for, and how.
#[pyclass(module = "nonholo._core", frozen)]
pub struct ValueFunction {
    pub inner: Arc<value::ValueFunction>,
}

#[pymethods]
impl ValueFunction {
    /// A value from its parts (as a file holds them).
    #[new]
    #[pyo3(signature = (grid, values, meaning, speed, omega_max, disturbance, report))]
    fn new(
        grid: &StateGrid,
        values: PyReadonlyArrayDyn<'_, f64>,
        meaning: &str,
        speed: [f64; 2],
        omega_max: f64,
        disturbance: [f64; 2],
        report: &SolveReport,
    ) -> PyResult<Self> {
        let values = values.as_array();
        if values.shape() != grid.inner.shape() {
            return Err(invalid(format!(
                "values has shape {:?}, expected the grid's {:?}",
                values.shape(),
                grid.inner.shape()
            )));
        }
        let inner = value::ValueFunction::new(
            grid.inner.clone(),
            values.iter().copied().collect(),
            value::Meaning::of(meaning).map_err(to_py)?,
            value::Unicycle { speed, omega_max, disturbance },
            report.inner,
        )
        .map_err(to_py)?;
        Ok(ValueFunction { inner: Arc::new(inner) })
    }

    #[getter]
    fn grid(&self) -> StateGrid {
        StateGrid { inner: self.inner.grid().clone() }
    }

    /// The values at the grid's points, an array of the grid's shape.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let shape = numpy::ndarray::IxDyn(self.inner.grid().shape());
        let array = numpy::ndarray::ArrayD::from_shape_vec(shape, self.inner.values().to_vec())
            .map_err(|e| invalid(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    #[getter]
    fn meaning(&self) -> &'static str {
        self.inner.meaning().name()
    }

    #[getter]
    fn speed(&self) -> [f64; 2] {
        self.inner.dynamics().speed
    }

    #[getter]
    fn omega_max(&self) -> f64 {
        self.inner.dynamics().omega_max
    }

    #[getter]
    fn disturbance(&self) -> [f64; 2] {
        self.inner.dynamics().disturbance
    }

    #[getter]
    fn report(&self) -> SolveReport {
        SolveReport { inner: *self.inner.report() }
    }

    /// The fraction of the grid's points in the value's set.
    fn fraction(&self) -> f64 {
        self.inner.fraction()
    }

    /// The values at `states` (n, axes), interpolated: (n,).
    fn at<'py>(&self, py: Python<'py>, states: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let states = states.as_array().iter().copied().collect::<Vec<f64>>();
        Ok(py.detach(|| self.inner.at_each(&states)).map_err(to_py)?.into_pyarray(py))
    }

    /// Whether each of `states` (n, axes) is in the value's set: (n,) booleans.
    fn contains<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let states = states.as_array().iter().copied().collect::<Vec<f64>>();
        let values = py.detach(|| self.inner.at_each(&states)).map_err(to_py)?;
        let meaning = self.inner.meaning();
        Ok(values.into_iter().map(|v| meaning.inside(v)).collect::<Vec<bool>>().into_pyarray(py))
    }

    /// The gradients at `states` (n, axes): (n·axes,), the caller reshapes.
    fn gradient<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let states = states.as_array().iter().copied().collect::<Vec<f64>>();
        Ok(py.detach(|| self.inner.gradient_each(&states)).map_err(to_py)?.into_pyarray(py))
    }
}

/// The dynamics of `robot` with `speed` and `disturbance`.
fn dynamics(robot: &Robot, speed: Option<[f64; 2]>, disturbance: [f64; 2]) -> PyResult<value::Unicycle> {
    value::Unicycle::of_robot(&robot.inner, speed, disturbance).map_err(to_py)
}

/// A target or the obstacles as Python gives them: discs (x, y, radius), or a map.
#[derive(FromPyObject)]
pub enum RegionArg<'py> {
    Map(PyRef<'py, OccupancyGrid>),
    Discs(Vec<(f64, f64, f64)>),
}

impl RegionArg<'_> {
    fn region(&self) -> value::Region {
        match self {
            RegionArg::Map(map) => value::Region::Map(map.inner.clone()),
            RegionArg::Discs(discs) => {
                value::Region::Discs(discs.iter().map(|&(x, y, radius)| value::Disc { x, y, radius }).collect())
            }
        }
    }

    fn obstacles(&self, inflation: f64) -> value::Obstacles {
        value::Obstacles { region: self.region(), inflation }
    }
}

/// Runs `solve` without the GIL, calling `progress(step, steps)` (a Python callable, if any)
/// with it; the first exception it raises is raised after the solve.
fn solving(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    solve: impl FnOnce(&mut dyn FnMut(usize, usize)) -> nonholo::Result<value::ValueFunction> + Send,
) -> PyResult<ValueFunction> {
    let mut failure: Option<PyErr> = None;
    let solved = py.detach(|| {
        solve(&mut |step, steps| {
            if let (Some(callback), None) = (&progress, &failure) {
                failure = Python::attach(|py| callback.call1(py, (step, steps)).err());
            }
        })
    });
    if let Some(error) = failure {
        return Err(error);
    }
    Ok(ValueFunction { inner: Arc::new(solved.map_err(to_py)?) })
}

/// The reach-avoid tube (a reach tube without obstacles); discs are (x, y, radius).
#[pyfunction]
#[pyo3(signature = (grid, robot, *, target, obstacles, inflation, horizon, speed, disturbance, cfl, progress))]
#[allow(clippy::too_many_arguments)]
pub fn reach_avoid(
    py: Python<'_>,
    grid: &StateGrid,
    robot: &Robot,
    target: RegionArg<'_>,
    obstacles: RegionArg<'_>,
    inflation: f64,
    horizon: f64,
    speed: Option<[f64; 2]>,
    disturbance: [f64; 2],
    cfl: f64,
    progress: Option<Py<PyAny>>,
) -> PyResult<ValueFunction> {
    let dynamics = dynamics(robot, speed, disturbance)?;
    let (target, obstacles) = (target.region(), obstacles.obstacles(inflation));
    solving(py, progress, |p| value::reach_avoid(&grid.inner, dynamics, &target, &obstacles, horizon, cfl, p))
}

/// The avoid tube, positive where safe.
#[pyfunction]
#[pyo3(signature = (grid, robot, *, obstacles, inflation, horizon, speed, disturbance, cfl, progress))]
#[allow(clippy::too_many_arguments)]
pub fn avoid(
    py: Python<'_>,
    grid: &StateGrid,
    robot: &Robot,
    obstacles: RegionArg<'_>,
    inflation: f64,
    horizon: f64,
    speed: Option<[f64; 2]>,
    disturbance: [f64; 2],
    cfl: f64,
    progress: Option<Py<PyAny>>,
) -> PyResult<ValueFunction> {
    let dynamics = dynamics(robot, speed, disturbance)?;
    let obstacles = obstacles.obstacles(inflation);
    solving(py, progress, |p| value::avoid(&grid.inner, dynamics, &obstacles, horizon, cfl, p))
}

/// The minimum time to `goal` by `method`: "value_iteration" (step, tolerance, max_sweeps) or
/// "level_set" (horizon, cfl).
#[pyfunction]
#[pyo3(signature = (grid, robot, *, goal, obstacles, inflation, speed, disturbance, method, step, tolerance, max_sweeps, horizon, cfl, progress))]
#[allow(clippy::too_many_arguments)]
pub fn minimum_time(
    py: Python<'_>,
    grid: &StateGrid,
    robot: &Robot,
    goal: RegionArg<'_>,
    obstacles: RegionArg<'_>,
    inflation: f64,
    speed: Option<[f64; 2]>,
    disturbance: [f64; 2],
    method: &str,
    step: Option<f64>,
    tolerance: f64,
    max_sweeps: usize,
    horizon: Option<f64>,
    cfl: f64,
    progress: Option<Py<PyAny>>,
) -> PyResult<ValueFunction> {
    let dynamics = dynamics(robot, speed, disturbance)?;
    let (goal, obstacles) = (goal.region(), obstacles.obstacles(inflation));
    let method = value::Method::of(method, value::min_time::Iteration { step, tolerance, max_sweeps }, horizon, cfl)
        .map_err(to_py)?;
    solving(py, progress, |p| value::minimum_time(&grid.inner, dynamics, &goal, &obstacles, &method, p))
}

/// The controller that follows `value` on `robot`.
#[pyfunction]
pub fn value_controller(value: &ValueFunction, robot: &Robot) -> PyResult<Controller> {
    Ok(Controller::wrap(value::ValueController::new(value.inner.clone(), robot.inner).map_err(to_py)?))
}

/// The safety filter of `nominal` (moved in) by the avoid value `value`.
#[pyfunction]
pub fn safety_filter(py: Python<'_>, nominal: &Controller, value: &ValueFunction, margin: f64) -> PyResult<Controller> {
    let nominal = nominal.take(py)?;
    Ok(Controller::wrap(value::SafetyFilter::new(nominal, value.inner.clone(), margin).map_err(to_py)?))
}
