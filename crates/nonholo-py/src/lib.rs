//! `nonholo._core`: converts arrays and errors and calls the core; no math of its own.

use std::sync::Arc;

use nonholo::flat::{self, Basis, FlatOptions, FlatState};
use nonholo::model;
use nonholo::timing::{time_optimal, LectureRescaling, Limits, OptimalOptions, UniformLaw};
use nonholo::{ArcLength, PathTrajectory, Sample, Trajectory as _};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(nonholo, InvalidInputError, PyValueError, "A parameter is outside what the call allows.");
create_exception!(nonholo, InfeasibleError, PyRuntimeError, "The input is valid but the problem has no answer.");

fn to_py(error: nonholo::Error) -> PyErr {
    match error {
        nonholo::Error::InvalidInput { .. } => InvalidInputError::new_err(error.to_string()),
        nonholo::Error::Infeasible(_) => InfeasibleError::new_err(error.to_string()),
    }
}

fn invalid(message: String) -> PyErr {
    InvalidInputError::new_err(message)
}

/// A fixed-size vector from a sequence, or an error naming the parameter and the layout.
fn fixed<const N: usize>(name: &str, values: Vec<f64>, layout: &str) -> PyResult<[f64; N]> {
    let count = values.len();
    values.try_into().map_err(|_| invalid(format!("{name} has {count} values, expected {N}: {layout}")))
}

fn samples_to_array<'py>(py: Python<'py>, samples: &[Sample]) -> Bound<'py, PyArray2<f64>> {
    let data: Vec<f64> = samples.iter().flat_map(|s| s.to_array()).collect();
    Array2::from_shape_vec((samples.len(), Sample::FIELDS), data).expect("rows of FIELDS values").into_pyarray(py)
}

/// A time-parameterized reference: a geometric path composed with a timing law.
#[pyclass(module = "nonholo._core", frozen)]
struct Trajectory {
    inner: PathTrajectory,
}

#[pymethods]
impl Trajectory {
    /// Duration [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Length of the geometric path [m].
    #[getter]
    fn length(&self) -> f64 {
        ArcLength::new(self.inner.path().as_ref()).length()
    }

    /// Samples at the times `t` [s] (each in [0, duration]): array (n, 11) with columns
    /// t, x, y, θ, V, ω, a, ẋ, ẏ, ẍ, ÿ.
    fn sample<'py>(&self, py: Python<'py>, t: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let times = t.as_slice().map_err(|_| invalid("t must be a contiguous 1-D float64 array".into()))?;
        let samples = py.detach(|| self.inner.sample_checked(times)).map_err(to_py)?;
        Ok(samples_to_array(py, &samples))
    }

    /// Samples at 0, dt, 2dt, … and the final time: array (n, 11).
    fn table<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let samples = self.inner.table(dt).map_err(to_py)?;
        Ok(samples_to_array(py, &samples))
    }

    /// The same path under the lecture's rescaling to |V| ≤ v_max, |ω| ≤ omega_max.
    #[pyo3(signature = (*, v_max, omega_max, grid = 1000))]
    fn rescaled(&self, v_max: f64, omega_max: f64, grid: usize) -> PyResult<Trajectory> {
        let law = LectureRescaling::new(self.inner.path().clone(), self.inner.law().clone(), v_max, omega_max, grid)
            .map_err(to_py)?;
        Ok(Trajectory { inner: self.inner.with_law(Arc::new(law)) })
    }

    /// The time-optimal law on the same path under |V| ≤ v_max, |ω| ≤ omega_max,
    /// |a| ≤ a_max, |ω̇| ≤ omega_dot_max and the drive's wheel-speed limit, from v_start to
    /// v_end [m/s]. Returns (trajectory, knot times [s], arc length at the knots [m], active
    /// bound names per knot, largest bound ratio between knots, refinement rounds, compute
    /// time [s]).
    #[pyo3(signature = (*, v_max, omega_max, a_max, omega_dot_max, drive, v_start, v_end, grid, between_tolerance, switch_rounds))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn time_optimal<'py>(
        &self,
        py: Python<'py>,
        v_max: f64,
        omega_max: f64,
        a_max: f64,
        omega_dot_max: f64,
        drive: Option<PyRef<'py, DiffDrive>>,
        v_start: f64,
        v_end: f64,
        grid: usize,
        between_tolerance: f64,
        switch_rounds: usize,
    ) -> PyResult<(Trajectory, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Vec<&'static str>, f64, usize, f64)>
    {
        let limits = Limits { v_max, omega_max, a_max, omega_dot_max, drive: drive.map(|d| d.inner) };
        let options = OptimalOptions { grid, between_tolerance, switch_rounds, ..Default::default() };
        let path = self.inner.path().clone();
        let (result, arc) = py
            .detach(|| {
                let result = time_optimal(path.as_ref(), &limits, v_start, v_end, options)?;
                let table = ArcLength::new(path.as_ref());
                let arc: Vec<f64> = result.law.knots().iter().map(|&u| table.s_at(path.as_ref(), u)).collect();
                Ok::<_, nonholo::Error>((result, arc))
            })
            .map_err(to_py)?;
        let times = result.law.knot_times().to_vec();
        let active = result.active.iter().map(|b| b.name()).collect();
        let trajectory = Trajectory { inner: self.inner.with_law(Arc::new(result.law)) };
        Ok((
            trajectory,
            times.into_pyarray(py),
            arc.into_pyarray(py),
            active,
            result.between_ratio,
            result.refinements,
            result.elapsed.as_secs_f64(),
        ))
    }

    /// The same path at the constant speed L/duration.
    fn uniform(&self, duration: f64) -> PyResult<Trajectory> {
        let law = UniformLaw::new(self.inner.path().clone(), duration).map_err(to_py)?;
        Ok(Trajectory { inner: self.inner.with_law(Arc::new(law)) })
    }

    /// Open-loop run by RK4 at step ≤ dt of the reference's inputs through a model:
    /// 'unicycle' integrates (V, ω), states [x, y, θ]; 'extended' integrates (a, ω), states
    /// [x, y, θ, V]. Returns (times (n,), states (n, 3 or 4)).
    #[pyo3(signature = (dt, *, model = "unicycle"))]
    #[allow(clippy::type_complexity)]
    fn open_loop<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        model: &str,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (times, states, width) = match model {
            "unicycle" => {
                let (t, s) = py.detach(|| nonholo::sim::open_loop_unicycle(&self.inner, dt)).map_err(to_py)?;
                (t, s.into_iter().flatten().collect::<Vec<f64>>(), 3)
            }
            "extended" => {
                let (t, s) = py.detach(|| nonholo::sim::open_loop_extended(&self.inner, dt)).map_err(to_py)?;
                (t, s.into_iter().flatten().collect::<Vec<f64>>(), 4)
            }
            other => return Err(invalid(format!("model='{other}' must be one of 'unicycle', 'extended'"))),
        };
        let states = Array2::from_shape_vec((times.len(), width), states).expect("n rows of the state width");
        Ok((times.into_pyarray(py), states.into_pyarray(py)))
    }
}

/// Plans a flat trajectory from `start` to `goal` ([x, y, θ, V] each) arriving at `tf` [s].
#[pyfunction]
#[pyo3(signature = (start, goal, tf, *, basis = "auto", rest_acceleration = None))]
fn plan_flat(
    start: Vec<f64>,
    goal: Vec<f64>,
    tf: f64,
    basis: &str,
    rest_acceleration: Option<f64>,
) -> PyResult<Trajectory> {
    let layout = "[x, y, theta, v]";
    let [x0, y0, th0, v0] = fixed::<4>("start", start, layout)?;
    let [x1, y1, th1, v1] = fixed::<4>("goal", goal, layout)?;
    let basis = match basis {
        "auto" => None,
        "cubic" => Some(Basis::Cubic),
        "quintic" => Some(Basis::Quintic),
        other => return Err(invalid(format!("basis='{other}' must be one of 'auto', 'cubic', 'quintic'"))),
    };
    let options = FlatOptions { basis, rest_acceleration };
    let plan =
        flat::plan(FlatState::new(x0, y0, th0, v0), FlatState::new(x1, y1, th1, v1), tf, options).map_err(to_py)?;
    Ok(Trajectory { inner: PathTrajectory::from_flat(plan) })
}

fn checked_step(dt: f64, state: &[f64], input: &[f64]) -> PyResult<()> {
    nonholo::error::positive("dt", dt, "s").map_err(to_py)?;
    for (name, values) in [("state", state), ("input", input)] {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(to_py(nonholo::Error::invalid(format!("{name}[{i}]"), values[i], "finite")));
        }
    }
    Ok(())
}

/// One unicycle step of `dt` [s] from [x, y, θ] under constant [V, ω]; method 'exact' or 'rk4'.
#[pyfunction]
#[pyo3(signature = (state, input, dt, *, method = "exact"))]
fn unicycle_step(state: Vec<f64>, input: Vec<f64>, dt: f64, method: &str) -> PyResult<[f64; 3]> {
    checked_step(dt, &state, &input)?;
    let state = fixed::<3>("state", state, "[x, y, theta]")?;
    let input = fixed::<2>("input", input, "[v, omega]")?;
    match method {
        "exact" => Ok(model::unicycle_step_exact(&state, input, dt)),
        "rk4" => Ok(model::unicycle_step_rk4(&state, input, dt)),
        other => Err(invalid(format!("method='{other}' must be one of 'exact', 'rk4'"))),
    }
}

/// One extended-unicycle step of `dt` [s] from [x, y, θ, V] under constant [a, ω].
#[pyfunction]
#[pyo3(signature = (state, input, dt, *, method = "exact"))]
fn extended_step(state: Vec<f64>, input: Vec<f64>, dt: f64, method: &str) -> PyResult<[f64; 4]> {
    checked_step(dt, &state, &input)?;
    let state = fixed::<4>("state", state, "[x, y, theta, v]")?;
    let input = fixed::<2>("input", input, "[a, omega]")?;
    match method {
        "exact" => Ok(model::extended_step_exact(&state, input, dt)),
        "rk4" => Ok(model::extended_step_rk4(&state, input, dt)),
        other => Err(invalid(format!("method='{other}' must be one of 'exact', 'rk4'"))),
    }
}

/// A differential drive: wheel radius [m], track width [m], wheel-speed limit [rad/s].
#[pyclass(module = "nonholo._core", frozen)]
struct DiffDrive {
    inner: nonholo::DiffDrive,
}

#[pymethods]
impl DiffDrive {
    #[new]
    #[pyo3(signature = (*, wheel_radius, track_width, wheel_speed_max = f64::INFINITY))]
    fn new(wheel_radius: f64, track_width: f64, wheel_speed_max: f64) -> PyResult<Self> {
        Ok(DiffDrive { inner: nonholo::DiffDrive::new(wheel_radius, track_width, wheel_speed_max).map_err(to_py)? })
    }

    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius()
    }

    #[getter]
    fn track_width(&self) -> f64 {
        self.inner.track_width()
    }

    #[getter]
    fn wheel_speed_max(&self) -> f64 {
        self.inner.wheel_speed_max()
    }

    /// (ω_L, ω_R) [rad/s] for (V [m/s], ω [rad/s]).
    fn wheel_speeds(&self, v: f64, omega: f64) -> [f64; 2] {
        self.inner.wheel_speeds(v, omega)
    }

    /// (V, ω) for wheel speeds (ω_L, ω_R) [rad/s].
    fn body_velocity(&self, wheel_left: f64, wheel_right: f64) -> [f64; 2] {
        self.inner.body_velocity(wheel_left, wheel_right)
    }

    /// (V, ω) scaled together so that both wheels respect the limit (curvature kept).
    fn saturate(&self, v: f64, omega: f64) -> [f64; 2] {
        self.inner.saturate(v, omega)
    }

    fn __repr__(&self) -> String {
        format!(
            "DiffDrive(wheel_radius={:?}, track_width={:?}, wheel_speed_max={:?})",
            self.inner.wheel_radius(),
            self.inner.track_width(),
            self.inner.wheel_speed_max()
        )
    }
}

/// Wraps an angle to [-π, π).
#[pyfunction]
fn wrap_angle(angle: f64) -> f64 {
    nonholo::wrap_angle(angle)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InvalidInputError", py.get_type::<InvalidInputError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add_class::<Trajectory>()?;
    m.add_class::<DiffDrive>()?;
    m.add_function(wrap_pyfunction!(plan_flat, m)?)?;
    m.add_function(wrap_pyfunction!(unicycle_step, m)?)?;
    m.add_function(wrap_pyfunction!(extended_step, m)?)?;
    m.add_function(wrap_pyfunction!(wrap_angle, m)?)?;
    Ok(())
}
