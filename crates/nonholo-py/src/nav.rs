//! The see-think-act navigator.

use std::sync::{Mutex, MutexGuard};

use nonholo::{control, nav};
use numpy::IntoPyArray;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use pyo3::types::PyDict;

use crate::control::park_gains;
use crate::convert::{column, count, fixed, invalid, noise, pose, rows, solver_columns, to_py};
use crate::maps::OccupancyGrid;
use crate::model::Robot;
use crate::settings::{to_dict, values_of};
use crate::trajectory::Trajectory;

/// The see-think-act navigator.
#[pyclass(module = "nonholo._core")]
pub struct Navigator {
    inner: Mutex<nav::Navigator>,
}

/// Which tracker the navigator builds for each plan, with its settings; checked when made,
/// and against the navigator's robot when the navigator is made.
#[pyclass(module = "nonholo._core", frozen)]
pub struct TrackerSpec {
    inner: nav::TrackerSpec,
}

#[pymethods]
impl TrackerSpec {
    /// The tracker `kind` with `settings` by name (the defaults for those left out), each
    /// checked; a field set at the run's period (the LQR's) takes the navigator's.
    #[new]
    #[pyo3(signature = (kind, settings = None))]
    fn new(kind: &str, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let kind = control::tracker_kind(kind).map_err(to_py)?;
        Ok(TrackerSpec { inner: nav::TrackerSpec { kind, settings: values_of(kind.fields, settings)? } })
    }

    /// The tracker's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.kind.name
    }

    /// Its settings by name.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        to_dict(py, &self.inner.settings)
    }

    fn __repr__(&self) -> String {
        format!("TrackerSpec({:?})", self.inner.kind.name)
    }
}

impl Navigator {
    /// The navigator, locked; a thread that waits for it releases the GIL meanwhile (the holder
    /// may be a `run_until` running without the GIL).
    fn lock<'a>(&'a self, py: Python<'_>) -> PyResult<MutexGuard<'a, nav::Navigator>> {
        self.inner
            .lock_py_attached(py)
            .map_err(|_| PyRuntimeError::new_err("the navigator is unusable: a call on it panicked"))
    }
}

#[pymethods]
impl Navigator {
    #[new]
    #[pyo3(signature = (map, *, start, goal, robot, margin, timing, tracker, park, period, input_noise, measurement_noise, seed, replan_deviation, goal_tolerance, max_time, obstacles))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        map: &OccupancyGrid,
        start: Vec<f64>,
        goal: Vec<f64>,
        robot: &Robot,
        margin: f64,
        timing: &str,
        tracker: &TrackerSpec,
        park: Option<&Bound<'_, PyDict>>,
        period: f64,
        input_noise: Vec<f64>,
        measurement_noise: Vec<f64>,
        seed: &Bound<'_, PyAny>,
        replan_deviation: f64,
        goal_tolerance: Vec<f64>,
        max_time: f64,
        obstacles: Vec<[f64; 4]>,
    ) -> PyResult<Self> {
        let config = nav::NavConfig {
            start: pose(start, "start")?,
            goal: pose(goal, "goal")?,
            robot: robot.inner,
            margin,
            timing: nav::Timing::ALL.into_iter().find(|t| t.name() == timing).ok_or_else(|| {
                let names: Vec<String> = nav::Timing::ALL.iter().map(|t| format!("'{}'", t.name())).collect();
                invalid(format!("timing='{timing}' must be one of {}", names.join(", ")))
            })?,
            tracker: tracker.inner.clone(),
            park: park_gains(park)?,
            period,
            noise: noise(input_noise, measurement_noise)?,
            seed: count("seed", seed)? as u64,
            replan_deviation,
            goal_tolerance: fixed("goal_tolerance", goal_tolerance, "[position, heading]")?,
            max_time,
            obstacles: obstacles.into_iter().map(|[t, x, y, radius]| nav::Obstacle { t, x, y, radius }).collect(),
        };
        let navigator = nav::Navigator::new(map.inner.clone(), config).map_err(to_py)?;
        Ok(Navigator { inner: Mutex::new(navigator) })
    }

    /// Steps until time t \[s\] or the end; returns the mode's name.
    fn run_until(&self, py: Python<'_>, t: f64) -> PyResult<&'static str> {
        let mut navigator = self.lock(py)?;
        let navigator: &mut nav::Navigator = &mut navigator;
        Ok(py.detach(|| navigator.run_until(t)).name())
    }

    /// (mode name, time \[s\], failure reason or None).
    fn status(&self, py: Python<'_>) -> PyResult<(&'static str, f64, Option<String>)> {
        let navigator = self.lock(py)?;
        Ok((navigator.mode().name(), navigator.time(), navigator.failure().map(ToString::to_string)))
    }

    /// The record, named: t (n,), states, estimates (n, 4), commands, limited, applied (n, 2),
    /// modes (n,), reference (n, 3) pose while tracking and errors (n, 2) to it (distance,
    /// |heading difference|; NaN in other modes), saturated, solver_failed, solver_status and
    /// solver_iterations (n,).
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let navigator = self.lock(py)?;
        let steps = navigator.steps();
        let out = PyDict::new(py);
        out.set_item("t", steps.iter().map(|s| s.t).collect::<Vec<_>>().into_pyarray(py))?;
        out.set_item("states", column(py, steps, |s| s.state))?;
        out.set_item("estimates", column(py, steps, |s| s.estimate))?;
        out.set_item("commands", column(py, steps, |s| s.command))?;
        out.set_item("limited", column(py, steps, |s| s.limited))?;
        out.set_item("applied", column(py, steps, |s| s.applied))?;
        out.set_item("modes", steps.iter().map(|s| s.mode.name()).collect::<Vec<_>>())?;
        let untracked = [f64::NAN; 3];
        out.set_item("reference", column(py, steps, |s| s.reference.map_or(untracked, |r| [r.x, r.y, r.theta])))?;
        out.set_item("errors", column(py, steps, |s| s.tracking_errors().unwrap_or([f64::NAN; 2])))?;
        out.set_item("saturated", steps.iter().map(|s| s.saturated).collect::<Vec<_>>())?;
        solver_columns(&out, steps.iter().map(|s| s.solver))?;
        Ok(out)
    }

    /// The plans, each named: t \[s\], reason, grid_path (n, 2) A* points \[m\], reference.
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let navigator = self.lock(py)?;
        navigator
            .plans()
            .iter()
            .map(|p| {
                let plan = PyDict::new(py);
                plan.set_item("t", p.t)?;
                plan.set_item("reason", p.reason.to_string())?;
                plan.set_item("grid_path", rows(py, 2, p.grid_path.iter().flatten().copied().collect()))?;
                plan.set_item("reference", Trajectory { inner: p.reference.clone() })?;
                Ok(plan)
            })
            .collect()
    }

    /// Summary numbers of the run, named: time \[s\], final errors \[m, rad\], driven length
    /// \[m\], time tracking and parking \[s\], RMS and largest tracking error \[m\], control
    /// effort, saturated fraction, and the periods whose tracker optimization failed.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let navigator = self.lock(py)?;
        let m = navigator.metrics();
        let out = PyDict::new(py);
        for (name, value) in [
            ("time", navigator.time()),
            ("final_position_error", m.final_position_error),
            ("final_heading_error", m.final_heading_error),
            ("driven_length", m.driven_length),
            ("time_tracking", m.time_tracking),
            ("time_parking", m.time_parking),
            ("rms_tracking_error", m.rms_tracking_error),
            ("max_tracking_error", m.max_tracking_error),
            ("control_effort", m.control_effort),
            ("saturated_fraction", m.saturated_fraction),
        ] {
            out.set_item(name, value)?;
        }
        out.set_item("solver_failures", m.solver_failures)?;
        Ok(out)
    }

    /// The map as it is now, with the obstacles that appeared.
    fn map(&self, py: Python<'_>) -> PyResult<OccupancyGrid> {
        let navigator = self.lock(py)?;
        Ok(OccupancyGrid { inner: navigator.map().clone() })
    }
}
