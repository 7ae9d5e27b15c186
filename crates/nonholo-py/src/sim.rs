//! Closed-loop simulation of a native or a Python controller on the one plant.

use nonholo::sim::{closed_loop, closed_loop_many, ClosedLoop, ClosedLoopOptions, Run};
use nonholo::Sample;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::control::{moved, Controller, PythonController};
use crate::convert::{column, count, fixed, invalid, noise, pose, samples_to_array, solver_columns, to_py};
use crate::model::Robot;
use crate::trajectory::Trajectory;

/// Closed-loop run of `controller` on the plant of its robot (a native controller's own; for
/// a Python controller, `robot` or the default). Returns a dict of named results: t (n,),
/// states, measured (n, 4), commands, limited, applied (n, 2), saturated, solver_failed,
/// solver_status, solver_iterations (n,), modes, metrics, stopped_at_goal, and with a reference
/// its samples (n, 14) at the step times and the errors (n, 2): distance, heading (else None).
#[pyfunction]
#[pyo3(signature = (controller, initial, *, robot, reference, goal, period, duration, input_noise, measurement_noise, delay, seed, stop_at_goal))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    initial: Vec<f64>,
    robot: Option<&Robot>,
    reference: Option<&Trajectory>,
    goal: Option<Vec<f64>>,
    period: f64,
    duration: f64,
    input_noise: Vec<f64>,
    measurement_noise: Vec<f64>,
    delay: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
    stop_at_goal: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let seed = count("seed", seed)? as u64;
    let options = run_options(period, duration, input_noise, measurement_noise, delay, seed, stop_at_goal)?;
    let initial: [f64; 4] = fixed("initial", initial, "[x, y, theta, v]")?;
    let goal = goal.map(|g| pose(g, "goal")).transpose()?;
    let reference = reference.map(|r| r.inner.as_ref() as &dyn nonholo::Trajectory);
    let run = if let Ok(native) = controller.cast::<Controller>() {
        native.borrow().with(py, |inner| {
            if let Some(robot) = robot.filter(|r| r.inner != *inner.robot()) {
                let own = Robot { inner: *inner.robot() };
                return Err(invalid(format!(
                    "robot={} differs from the controller's {}: a native controller runs on the robot it was built for",
                    robot.__repr__(),
                    own.__repr__()
                )));
            }
            py.detach(|| closed_loop(inner, initial, reference, goal, &options)).map_err(to_py)
        })??
    } else {
        let robot = robot.map_or_else(nonholo::Robot::default, |r| r.inner);
        let mut wrapper = PythonController { object: controller.clone().unbind(), robot, error: None };
        let run = closed_loop(&mut wrapper, initial, reference, goal, &options);
        if let Some(error) = wrapper.error {
            return Err(error);
        }
        run.map_err(to_py)?
    };
    results(py, &run)
}

/// Closed-loop runs of native `controllers`, each from its row of `initials` (n, 4) with its
/// seed, in parallel over the cores without the GIL; the other settings as `simulate`'s.
/// Returns a list of the runs' results as `simulate` gives them, or (`trajectories` false)
/// their metrics only, as columns: one array per metric and `stopped_at_goal`, a value per run.
#[pyfunction]
#[pyo3(signature = (controllers, initials, seeds, *, reference, goal, period, duration, input_noise, measurement_noise, delay, stop_at_goal, trajectories))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_many<'py>(
    py: Python<'py>,
    controllers: Vec<Bound<'py, PyAny>>,
    initials: numpy::PyReadonlyArray2<'py, f64>,
    seeds: Vec<Bound<'py, PyAny>>,
    reference: Option<&Trajectory>,
    goal: Option<Vec<f64>>,
    period: f64,
    duration: f64,
    input_noise: Vec<f64>,
    measurement_noise: Vec<f64>,
    delay: &Bound<'py, PyAny>,
    stop_at_goal: Option<Vec<f64>>,
    trajectories: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let options = ClosedLoopOptions {
        record: trajectories,
        ..run_options(period, duration, input_noise, measurement_noise, delay, 0, stop_at_goal)?
    };
    let seeds = seeds
        .iter()
        .enumerate()
        .map(|(i, seed)| count(&format!("seeds[{i}]"), seed).map(|seed| seed as u64))
        .collect::<PyResult<Vec<u64>>>()?;
    let initials = initials.as_array();
    let n = controllers.len();
    if initials.shape() != [n, 4] || seeds.len() != n {
        let shape = initials.shape();
        return Err(invalid(format!(
            "initials has shape ({}, {}) and seeds {} values for {n} controllers: one [x, y, theta, v] and one seed each",
            shape[0],
            shape[1],
            seeds.len()
        )));
    }
    crate::convert::finite_array("initials", &initials)?;
    let goal = goal.map(|g| pose(g, "goal")).transpose()?;
    let reference = reference.map(|r| r.inner.as_ref() as &dyn nonholo::Trajectory);
    let natives = controllers
        .iter()
        .enumerate()
        .map(|(i, c)| {
            c.cast::<Controller>().map_err(|_| {
                invalid(format!(
                    "controllers[{i}] is not a native controller (nonholo's trackers and regulators); run a controller \
                     of your own with simulate"
                ))
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let mut first = std::collections::HashMap::with_capacity(n);
    for (i, c) in natives.iter().enumerate() {
        if let Some(j) = first.insert(c.as_ptr(), i) {
            return Err(invalid(format!(
                "controllers[{i}] is controllers[{j}]: each run needs a controller of its own"
            )));
        }
    }
    let borrowed: Vec<_> = natives.iter().map(|c| c.borrow()).collect();
    let mut guards = borrowed.iter().map(|c| c.lock(py)).collect::<PyResult<Vec<_>>>()?;
    let mut runs = guards
        .iter_mut()
        .zip(initials.rows())
        .zip(&seeds)
        .map(|((guard, initial), &seed)| {
            let controller = guard.as_mut().ok_or_else(moved)?;
            Ok(Run { controller: controller.as_mut(), initial: [initial[0], initial[1], initial[2], initial[3]], seed })
        })
        .collect::<PyResult<Vec<Run<'_>>>>()?;
    let outcomes = py.detach(|| closed_loop_many(&mut runs, reference, goal, &options)).map_err(to_py)?;
    let runs = outcomes.into_iter().collect::<nonholo::Result<Vec<_>>>().map_err(to_py)?;
    if trajectories {
        let results = runs.iter().map(|run| results(py, run)).collect::<PyResult<Vec<_>>>()?;
        return Ok(pyo3::types::PyList::new(py, results)?.into_any());
    }
    let columns = PyDict::new(py);
    for (i, (name, _)) in metric_values(&nonholo::sim::Metrics::default()).into_iter().enumerate() {
        let values: Vec<f64> = runs.iter().map(|run| metric_values(&run.metrics)[i].1).collect();
        columns.set_item(name, values.into_pyarray(py))?;
    }
    let failures: Vec<u64> = runs.iter().map(|run| run.metrics.solver_failures as u64).collect();
    columns.set_item("solver_failures", failures.into_pyarray(py))?;
    let stopped: Vec<bool> = runs.iter().map(|run| run.stopped_at_goal).collect();
    columns.set_item("stopped_at_goal", stopped.into_pyarray(py))?;
    Ok(columns.into_any())
}

/// The settings of a run, each checked by name (the period and duration by the core).
fn run_options(
    period: f64,
    duration: f64,
    input_noise: Vec<f64>,
    measurement_noise: Vec<f64>,
    delay: &Bound<'_, PyAny>,
    seed: u64,
    stop_at_goal: Option<Vec<f64>>,
) -> PyResult<ClosedLoopOptions> {
    Ok(ClosedLoopOptions {
        period,
        duration,
        noise: noise(input_noise, measurement_noise)?,
        delay: count("delay", delay)?,
        seed,
        stop_at_goal: stop_at_goal.map(|s| fixed("stop_at_goal", s, "[position, heading]")).transpose()?,
        record: true,
    })
}

/// The real-valued metrics by name (all but the count of solver failures).
fn metric_values(m: &nonholo::sim::Metrics) -> [(&'static str, f64); 9] {
    [
        ("rms_position_error", m.rms_position_error),
        ("max_position_error", m.max_position_error),
        ("rms_heading_error", m.rms_heading_error),
        ("max_heading_error", m.max_heading_error),
        ("final_position_error", m.final_position_error),
        ("final_heading_error", m.final_heading_error),
        ("time_to_goal", m.time_to_goal),
        ("control_effort", m.control_effort),
        ("saturated_fraction", m.saturated_fraction),
    ]
}

/// A run's metrics by name.
fn metrics<'py>(py: Python<'py>, run: &ClosedLoop) -> PyResult<Bound<'py, PyDict>> {
    let metrics = PyDict::new(py);
    for (name, value) in metric_values(&run.metrics) {
        metrics.set_item(name, value)?;
    }
    metrics.set_item("solver_failures", run.metrics.solver_failures)?;
    Ok(metrics)
}

fn results<'py>(py: Python<'py>, run: &ClosedLoop) -> PyResult<Bound<'py, PyDict>> {
    let steps = &run.steps;
    let out = PyDict::new(py);
    out.set_item("t", steps.iter().map(|s| s.t).collect::<Vec<_>>().into_pyarray(py))?;
    out.set_item("states", column(py, steps, |s| s.state))?;
    out.set_item("measured", column(py, steps, |s| s.measured))?;
    out.set_item("commands", column(py, steps, |s| s.command))?;
    out.set_item("limited", column(py, steps, |s| s.limited))?;
    out.set_item("applied", column(py, steps, |s| s.applied))?;
    out.set_item("saturated", steps.iter().map(|s| s.saturated).collect::<Vec<_>>())?;
    solver_columns(&out, steps.iter().map(|s| s.solver))?;
    out.set_item("modes", steps.iter().map(|s| s.mode.name()).collect::<Vec<_>>())?;
    out.set_item("metrics", metrics(py, run)?)?;
    out.set_item("stopped_at_goal", run.stopped_at_goal)?;
    let (samples, errors) = if run.tracked.is_empty() {
        (None, None)
    } else {
        let samples: Vec<Sample> = run.tracked.iter().map(|(sample, _)| *sample).collect();
        let errors = column(py, &run.tracked, |(_, errors)| *errors);
        (Some(samples_to_array(py, &samples)), Some(errors))
    };
    out.set_item("reference", samples)?;
    out.set_item("errors", errors)?;
    Ok(out)
}
