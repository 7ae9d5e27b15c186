//! `nonholo._core`: converts arrays and errors and calls the core; no math of its own.

use std::sync::{Arc, Mutex};

use nonholo::flat::{self, Basis, FlatOptions, FlatState};
use nonholo::model;
use nonholo::plan::{Occupancy, Thresholds};
use nonholo::sim::{closed_loop, ClosedLoopOptions};
use nonholo::timing::{time_optimal, LectureRescaling, Limits, OptimalOptions, UniformLaw};
use nonholo::{control, nav, Pose};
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

/// A count or an index: a Python integer ≥ 0, or an error naming the parameter.
fn count(name: &str, value: &Bound<'_, PyAny>) -> PyResult<usize> {
    value.extract::<usize>().map_err(|_| {
        let too_large = value.is_instance_of::<pyo3::types::PyInt>() && value.gt(0).unwrap_or(false);
        let allowed = if too_large { format!("<= {}", usize::MAX) } else { "an integer >= 0".into() };
        invalid(format!("{name}={value:?} must be {allowed}"))
    })
}

/// A grid cell: (column, row) integers ≥ 0, or an error naming the parameter.
fn cell(name: &str, value: &Bound<'_, PyAny>) -> PyResult<(usize, usize)> {
    value.extract().map_err(|_| invalid(format!("{name}={value:?} must be a (column, row) of integers >= 0")))
}

/// Arguments that must be finite, each named in the error.
fn finite<const N: usize>(values: [(&str, f64); N]) -> PyResult<()> {
    values.into_iter().try_for_each(|(name, value)| nonholo::error::finite(name, value).map(drop).map_err(to_py))
}

/// The elements of `values` must be finite; the error names `name[i]`.
fn finite_each(name: &str, values: &[f64]) -> PyResult<()> {
    nonholo::error::finite_each(name, values).map_err(to_py)
}

/// A fixed-size vector from a sequence, or an error naming the parameter and the layout.
fn fixed<const N: usize>(name: &str, values: Vec<f64>, layout: &str) -> PyResult<[f64; N]> {
    let count = values.len();
    let noun = if count == 1 { "value" } else { "values" };
    values.try_into().map_err(|_| invalid(format!("{name} has {count} {noun}, expected {N}: {layout}")))
}

/// The layouts of the LQR and MPC weights.
const Q_LAYOUT: &str = "[q_x, q_y, q_theta]";
const R_LAYOUT: &str = "[r_v, r_omega]";

/// The input and measurement noise deviations from sequences of 2 and 4.
fn noises(input: Vec<f64>, measurement: Vec<f64>) -> PyResult<([f64; 2], [f64; 4])> {
    Ok((
        fixed("input_noise", input, "[sigma_v, sigma_omega]")?,
        fixed("measurement_noise", measurement, "[sigma_x, sigma_y, sigma_theta, sigma_v]")?,
    ))
}

/// A 1-D and a 2-D array (times and states, values and coordinates).
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// What `simulate` returns to Python.
type SimulateOutput<'py> = (
    Bound<'py, PyArray2<f64>>,
    Vec<bool>,
    Vec<(&'static str, f64)>,
    bool,
    Option<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)>,
);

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
    /// Duration \[s\].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Length of the geometric path \[m\].
    #[getter]
    fn length(&self) -> f64 {
        ArcLength::new(self.inner.path().as_ref()).length()
    }

    /// Samples at the times `t` \[s\] (each in [0, duration]): array (n, 11) with columns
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
    #[pyo3(signature = (*, v_max, omega_max, grid))]
    fn rescaled(&self, v_max: f64, omega_max: f64, grid: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
        let grid = count("grid", grid)?;
        let law = LectureRescaling::new(self.inner.path().clone(), self.inner.law().clone(), v_max, omega_max, grid)
            .map_err(to_py)?;
        Ok(Trajectory { inner: self.inner.with_law(Arc::new(law)) })
    }

    /// The time-optimal law on the same path under |V| ≤ v_max, |ω| ≤ omega_max,
    /// |a| ≤ a_max, |ω̇| ≤ omega_dot_max and the drive's wheel-speed limit, from v_start to
    /// v_end [m/s] (slow_start: or slower at the start, where the bounds do not allow v_start). Returns (trajectory, knot times \[s\], arc length at the knots \[m\], active
    /// bound names per knot, largest bound ratio between knots or None when unchecked,
    /// refinement rounds, compute time \[s\]).
    #[pyo3(signature = (*, v_max, omega_max, a_max, omega_dot_max, drive, v_start, v_end, grid, between_tolerance, switch_rounds, slow_start))]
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
        grid: &Bound<'py, PyAny>,
        between_tolerance: f64,
        switch_rounds: &Bound<'py, PyAny>,
        slow_start: bool,
    ) -> PyResult<(
        Trajectory,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Vec<&'static str>,
        Option<f64>,
        usize,
        f64,
    )> {
        let limits = Limits { v_max, omega_max, a_max, omega_dot_max, drive: drive.map(|d| d.inner) };
        let (grid, switch_rounds) = (count("grid", grid)?, count("switch_rounds", switch_rounds)?);
        let options = OptimalOptions { grid, between_tolerance, switch_rounds, slow_start, ..Default::default() };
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

/// Plans a flat trajectory from `start` to `goal` ([x, y, θ, V] each) arriving at `tf` \[s\].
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

fn constant_speed(path: impl nonholo::Path + 'static, speed: f64) -> PyResult<Trajectory> {
    nonholo::error::positive("speed", speed, "m/s").map_err(to_py)?;
    let (u0, u1) = path.domain();
    let law = nonholo::PhaseProfile::new(vec![u0, u1], &[speed, speed]).map_err(to_py)?;
    Ok(Trajectory { inner: PathTrajectory::new(Arc::new(path), Arc::new(law)) })
}

/// A straight line from (x, y) along θ, `length` \[m\] at `speed` [m/s].
#[pyfunction]
#[pyo3(signature = (x, y, theta, *, length, speed))]
fn line(x: f64, y: f64, theta: f64, length: f64, speed: f64) -> PyResult<Trajectory> {
    constant_speed(nonholo::path::Segment::new(x, y, theta, length).map_err(to_py)?, speed)
}

/// A counter-clockwise circle about (cx, cy) starting at its lowest point, `laps` times.
#[pyfunction]
#[pyo3(signature = (cx, cy, *, radius, speed, laps))]
fn circle(cx: f64, cy: f64, radius: f64, speed: f64, laps: f64) -> PyResult<Trajectory> {
    let sweep = 2.0 * std::f64::consts::PI * nonholo::error::positive("laps", laps, "").map_err(to_py)?;
    let arc = nonholo::path::CircularArc::new([cx, cy], radius, -std::f64::consts::FRAC_PI_2, sweep).map_err(to_py)?;
    constant_speed(arc, speed)
}

/// A figure eight of half-width `size` \[m\] about (cx, cy), one lap in `period` \[s\].
#[pyfunction]
#[pyo3(signature = (cx, cy, *, size, period, laps))]
fn figure_eight(cx: f64, cy: f64, size: f64, period: f64, laps: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let path = nonholo::path::FigureEight::new([cx, cy], size, period, count("laps", laps)?).map_err(to_py)?;
    let law = nonholo::PhaseProfile::identity(nonholo::Path::domain(&path));
    Ok(Trajectory { inner: PathTrajectory::new(Arc::new(path), Arc::new(law)) })
}

fn checked_step(dt: f64, state: &[f64], input: &[f64]) -> PyResult<()> {
    nonholo::error::positive("dt", dt, "s").map_err(to_py)?;
    finite_each("state", state)?;
    finite_each("input", input)
}

/// One unicycle step of `dt` \[s\] from [x, y, θ] under constant [V, ω]; method 'exact' or 'rk4'.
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

/// One extended-unicycle step of `dt` \[s\] from [x, y, θ, V] under constant [a, ω].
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

/// A differential drive: wheel radius \[m\], track width \[m\], wheel-speed limit [rad/s].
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
    fn wheel_speeds(&self, v: f64, omega: f64) -> PyResult<[f64; 2]> {
        finite([("v", v), ("omega", omega)])?;
        Ok(self.inner.wheel_speeds(v, omega))
    }

    /// (V, ω) for wheel speeds (ω_L, ω_R) [rad/s].
    fn body_velocity(&self, wheel_left: f64, wheel_right: f64) -> PyResult<[f64; 2]> {
        finite([("wheel_left", wheel_left), ("wheel_right", wheel_right)])?;
        Ok(self.inner.body_velocity(wheel_left, wheel_right))
    }

    /// (V, ω) scaled together so that both wheels respect the limit (curvature kept).
    fn saturate(&self, v: f64, omega: f64) -> PyResult<[f64; 2]> {
        finite([("v", v), ("omega", omega)])?;
        Ok(self.inner.saturate(v, omega))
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

/// A native controller. Built by the functions below; `take` moves it into a composite
/// (the switch), after which this handle is empty.
#[pyclass(module = "nonholo._core")]
struct Controller {
    inner: Mutex<Option<Box<dyn control::Controller>>>,
}

impl Controller {
    fn wrap(controller: impl control::Controller + 'static) -> Controller {
        Controller { inner: Mutex::new(Some(Box::new(controller))) }
    }

    fn take(&self) -> PyResult<Box<dyn control::Controller>> {
        self.inner
            .lock()
            .map_err(|_| invalid("the controller is unusable after a panic".into()))?
            .take()
            .ok_or_else(|| invalid("this controller was moved into another controller; build a new one".into()))
    }

    fn with<R>(&self, f: impl FnOnce(&mut dyn control::Controller) -> R) -> PyResult<R> {
        let mut guard = self.inner.lock().map_err(|_| invalid("the controller is unusable after a panic".into()))?;
        let controller = guard
            .as_mut()
            .ok_or_else(|| invalid("this controller was moved into another controller; build a new one".into()))?;
        Ok(f(controller.as_mut()))
    }
}

#[pymethods]
impl Controller {
    /// The command (V [m/s], ω [rad/s]) at time t \[s\] for the measured [x, y, θ, V].
    fn command(&self, t: f64, state: Vec<f64>) -> PyResult<[f64; 2]> {
        let state: [f64; 4] = fixed("state", state, "[x, y, theta, v]")?;
        finite([("t", t)])?;
        finite_each("state", &state)?;
        self.with(|c| c.command(t, &state))
    }

    /// Forgets the controller's internal state.
    fn reset(&self) -> PyResult<()> {
        self.with(|c| c.reset())
    }
}

fn reference_of(reference: &Trajectory) -> Arc<dyn nonholo::Trajectory> {
    Arc::new(reference.inner.clone())
}

/// Flatness-based dynamic feedback linearization tracker.
#[pyfunction]
#[pyo3(signature = (reference, *, kpx, kdx, kpy, kdy, v_min, v_max))]
#[allow(clippy::too_many_arguments)]
fn flatness_tracker(
    reference: &Trajectory,
    kpx: f64,
    kdx: f64,
    kpy: f64,
    kdy: f64,
    v_min: f64,
    v_max: f64,
) -> PyResult<Controller> {
    let gains = control::FlatnessGains { kpx, kdx, kpy, kdy };
    Ok(Controller::wrap(control::FlatnessTracker::new(reference_of(reference), gains, v_min, v_max).map_err(to_py)?))
}

/// The core's default settings of each controller, by kind: {kind: {setting: value}}.
#[pyfunction]
fn controller_defaults(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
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
    let v_min = control::FlatnessTracker::DEFAULT_V_MIN;
    all.set_item(
        "flatness",
        table(&[("kpx", f.kpx), ("kdx", f.kdx), ("kpy", f.kpy), ("kdy", f.kdy), ("v_min", v_min)])?,
    )?;
    all.set_item(
        "pure_pursuit",
        table(&[("lookahead", p.lookahead), ("lookahead_time", p.lookahead_time), ("kv", p.kv)])?,
    )?;
    let lqr = table(&[("period", l.period)])?;
    lqr.set_item("q", l.q.to_vec())?;
    lqr.set_item("r", l.r.to_vec())?;
    all.set_item("lqr", lqr)?;
    all.set_item("kanayama", table(&[("kx", k.kx), ("ky", k.ky), ("ktheta", k.ktheta)])?)?;
    let mpc = table(&[
        ("period", m.period),
        ("v_max", m.v_max),
        ("omega_max", m.omega_max),
        ("a_max", m.a_max),
        ("omega_dot_max", m.omega_dot_max),
    ])?;
    mpc.set_item("horizon", m.horizon)?;
    mpc.set_item("q", m.q.to_vec())?;
    mpc.set_item("r", m.r.to_vec())?;
    all.set_item("mpc", mpc)?;
    all.set_item("posture", table(&[("k1", a.k1), ("k2", a.k2), ("k3", a.k3)])?)?;
    Ok(all)
}

/// (kp, kd) for damping ratio ζ and natural frequency ω_n [rad/s].
#[pyfunction]
#[pyo3(signature = (*, zeta, omega_n))]
fn flatness_gains_from_damping(zeta: f64, omega_n: f64) -> PyResult<(f64, f64)> {
    let g = control::FlatnessGains::from_damping(zeta, omega_n).map_err(to_py)?;
    Ok((g.kpx, g.kdx))
}

/// Pure pursuit with a lookahead distance \[m\] and time \[s\].
#[pyfunction]
#[pyo3(signature = (reference, *, lookahead, lookahead_time, kv))]
fn pure_pursuit(reference: &Trajectory, lookahead: f64, lookahead_time: f64, kv: f64) -> PyResult<Controller> {
    let settings = control::PursuitSettings { lookahead, lookahead_time, kv };
    Ok(Controller::wrap(control::PurePursuit::new(reference_of(reference), settings).map_err(to_py)?))
}

/// Time-varying LQR on the linearized error dynamics.
#[pyfunction]
#[pyo3(signature = (reference, *, q, r, period))]
fn lqr_tracker(reference: &Trajectory, q: Vec<f64>, r: Vec<f64>, period: f64) -> PyResult<Controller> {
    let (q, r) = (fixed("q", q, Q_LAYOUT)?, fixed("r", r, R_LAYOUT)?);
    let weights = control::LqrWeights { q, r, period };
    Ok(Controller::wrap(control::LqrTracker::new(reference_of(reference), weights).map_err(to_py)?))
}

/// Kanayama et al. (1990) nonlinear tracking law.
#[pyfunction]
#[pyo3(signature = (reference, *, kx, ky, ktheta))]
fn kanayama_tracker(reference: &Trajectory, kx: f64, ky: f64, ktheta: f64) -> PyResult<Controller> {
    let gains = control::KanayamaGains { kx, ky, ktheta };
    Ok(Controller::wrap(control::KanayamaTracker::new(reference_of(reference), gains).map_err(to_py)?))
}

/// Linear time-varying MPC solved by Clarabel.
#[pyfunction]
#[pyo3(signature = (reference, *, horizon, period, q, r, v_max, omega_max, a_max, omega_dot_max))]
#[allow(clippy::too_many_arguments)]
fn mpc_tracker(
    reference: &Trajectory,
    horizon: &Bound<'_, PyAny>,
    period: f64,
    q: Vec<f64>,
    r: Vec<f64>,
    v_max: f64,
    omega_max: f64,
    a_max: f64,
    omega_dot_max: f64,
) -> PyResult<Controller> {
    let horizon = count("horizon", horizon)?;
    let (q, r) = (fixed("q", q, Q_LAYOUT)?, fixed("r", r, R_LAYOUT)?);
    let settings = control::MpcSettings { horizon, period, q, r, v_max, omega_max, a_max, omega_dot_max };
    Ok(Controller::wrap(control::MpcTracker::new(reference_of(reference), settings).map_err(to_py)?))
}

/// A pose [x, y, θ] from a sequence of three finite numbers, or an error naming it.
fn pose(values: Vec<f64>, name: &str) -> PyResult<Pose> {
    let [x, y, theta] = fixed(name, values, "[x, y, theta]")?;
    finite_each(name, &[x, y, theta])?;
    Ok(Pose::new(x, y, theta))
}

/// Aicardi et al. (1995) posture regulator to goal [x, y, θ].
#[pyfunction]
#[pyo3(signature = (goal, *, k1, k2, k3))]
fn posture_regulator(goal: Vec<f64>, k1: f64, k2: f64, k3: f64) -> PyResult<Controller> {
    let gains = control::AicardiGains { k1, k2, k3 };
    Ok(Controller::wrap(control::PostureRegulator::new(pose(goal, "goal")?, gains).map_err(to_py)?))
}

/// The Aicardi Lyapunov function ½ρ² + ½(α² + k3δ²) and the polar coordinates (ρ, α, δ) of
/// states (n, ≥3) with respect to goal.
#[pyfunction]
#[pyo3(signature = (goal, states, *, k1, k2, k3))]
fn posture_lyapunov<'py>(
    py: Python<'py>,
    goal: Vec<f64>,
    states: numpy::PyReadonlyArray2<'py, f64>,
    k1: f64,
    k2: f64,
    k3: f64,
) -> PyResult<ArrayPair<'py>> {
    let goal = pose(goal, "goal")?;
    let regulator = control::PostureRegulator::new(goal, control::AicardiGains { k1, k2, k3 }).map_err(to_py)?;
    let states = states.as_array();
    if states.ncols() < 3 {
        return Err(invalid(format!("states has shape {:?}, expected (n, 3) or (n, 4)", states.shape())));
    }
    let mut values = Vec::with_capacity(states.nrows());
    let mut coordinates = Vec::with_capacity(3 * states.nrows());
    for row in states.rows() {
        let state = [row[0], row[1], row[2], 0.0];
        values.push(regulator.lyapunov(&state));
        coordinates.extend(control::posture::polar(&state, &goal));
    }
    let coordinates = Array2::from_shape_vec((values.len(), 3), coordinates).expect("n rows of 3");
    Ok((values.into_pyarray(py), coordinates.into_pyarray(py)))
}

/// Track, then park: hands over from `tracker` to `park` (both moved in).
#[pyfunction]
#[pyo3(signature = (tracker, park_goal, *, k1, k2, k3, reference_end, handover_time, handover_radius))]
#[allow(clippy::too_many_arguments)]
fn track_then_park(
    tracker: &Controller,
    park_goal: Vec<f64>,
    k1: f64,
    k2: f64,
    k3: f64,
    reference_end: f64,
    handover_time: f64,
    handover_radius: f64,
) -> PyResult<Controller> {
    let park = control::PostureRegulator::new(pose(park_goal, "goal")?, control::AicardiGains { k1, k2, k3 })
        .map_err(to_py)?;
    let switch = control::TrackThenPark::new(tracker.take()?, park, reference_end, handover_time, handover_radius)
        .map_err(to_py)?;
    Ok(Controller::wrap(switch))
}

/// A controller written in Python: any object with `command(t, state) -> (v, omega)` and
/// `reset()`. A Python exception stops the run and is raised again.
struct PythonController {
    object: Py<PyAny>,
    error: Option<PyErr>,
}

impl control::Controller for PythonController {
    fn command(&mut self, t: f64, state: &[f64; 4]) -> [f64; 2] {
        if self.error.is_some() {
            return [f64::NAN; 2];
        }
        Python::attach(|py| {
            let result = self
                .object
                .call_method1(py, "command", (t, (state[0], state[1], state[2], state[3])))
                .and_then(|r| r.extract::<(f64, f64)>(py));
            match result {
                Ok((v, omega)) => [v, omega],
                Err(e) => {
                    self.error = Some(e);
                    [f64::NAN; 2]
                }
            }
        })
    }

    fn reset(&mut self) {
        if self.error.is_none() {
            if let Err(e) = Python::attach(|py| self.object.call_method0(py, "reset").map(|_| ())) {
                self.error = Some(e);
            }
        }
    }
}

/// Closed-loop run; returns (steps (n, 13): t, state[4], measured[4], command[2], applied[2];
/// saturated (n,); metrics; stopped_at_goal; with a reference, its samples (n, 11) at the
/// step times (its final pose at rest after its end) and the errors (n, 2): distance, heading).
#[pyfunction]
#[pyo3(signature = (controller, initial, *, reference, goal, period, duration, input_noise, measurement_noise, v_max, omega_max, a_max, delay, seed, stop_at_goal))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    initial: Vec<f64>,
    reference: Option<&Trajectory>,
    goal: Option<Vec<f64>>,
    period: f64,
    duration: f64,
    input_noise: Vec<f64>,
    measurement_noise: Vec<f64>,
    v_max: f64,
    omega_max: f64,
    a_max: f64,
    delay: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
    stop_at_goal: Option<Vec<f64>>,
) -> PyResult<SimulateOutput<'py>> {
    let (delay, seed) = (count("delay", delay)?, count("seed", seed)? as u64);
    let initial: [f64; 4] = fixed("initial", initial, "[x, y, theta, v]")?;
    let (input_noise, measurement_noise) = noises(input_noise, measurement_noise)?;
    let stop_at_goal = stop_at_goal.map(|s| fixed("stop_at_goal", s, "[position, heading]")).transpose()?;
    let options = ClosedLoopOptions {
        period,
        duration,
        input_noise,
        measurement_noise,
        v_max,
        omega_max,
        a_max,
        delay,
        seed,
        stop_at_goal,
    };
    let goal = goal.map(|g| pose(g, "goal")).transpose()?;
    let reference = reference.map(|r| &r.inner as &dyn nonholo::Trajectory);
    let run = if let Ok(native) = controller.cast::<Controller>() {
        let native = native.borrow();
        let mut guard = native.inner.lock().map_err(|_| invalid("the controller is unusable after a panic".into()))?;
        let inner =
            guard.as_mut().ok_or_else(|| invalid("this controller was moved into another controller".into()))?;
        py.detach(|| closed_loop(inner.as_mut(), initial, reference, goal, &options)).map_err(to_py)?
    } else {
        let mut wrapper = PythonController { object: controller.clone().unbind(), error: None };
        let run = closed_loop(&mut wrapper, initial, reference, goal, &options);
        if let Some(error) = wrapper.error {
            return Err(error);
        }
        run.map_err(to_py)?
    };
    let n = run.steps.len();
    let data: Vec<f64> = run
        .steps
        .iter()
        .flat_map(|s| {
            let mut row = vec![s.t];
            row.extend(s.state);
            row.extend(s.measured);
            row.extend(s.command);
            row.extend(s.applied);
            row
        })
        .collect();
    let m = run.metrics;
    let metrics = vec![
        ("rms_position_error", m.rms_position_error),
        ("max_position_error", m.max_position_error),
        ("rms_heading_error", m.rms_heading_error),
        ("max_heading_error", m.max_heading_error),
        ("final_position_error", m.final_position_error),
        ("final_heading_error", m.final_heading_error),
        ("time_to_goal", m.time_to_goal),
        ("control_effort", m.control_effort),
        ("saturated_fraction", m.saturated_fraction),
    ];
    let steps = Array2::from_shape_vec((n, 13), data).expect("n rows of 13");
    let tracked = reference.map(|r| {
        let samples: Vec<Sample> = run.steps.iter().map(|s| control::reference_at(r, s.t)).collect();
        let errors: Vec<f64> =
            run.steps.iter().zip(&samples).flat_map(|(s, r)| nonholo::sim::tracking_errors(&s.state, r)).collect();
        let errors = Array2::from_shape_vec((n, 2), errors).expect("n rows of 2").into_pyarray(py);
        (samples_to_array(py, &samples), errors)
    });
    Ok((steps.into_pyarray(py), run.steps.iter().map(|s| s.saturated).collect(), metrics, run.stopped_at_goal, tracked))
}

/// An occupancy grid (row 0 = lowest y): 0 free, 1 occupied, 2 unknown.
#[pyclass(module = "nonholo._core", frozen)]
struct OccupancyGrid {
    inner: nonholo::plan::OccupancyGrid,
}

#[pymethods]
impl OccupancyGrid {
    /// From cell codes (height, width) u8 (0 free, 1 occupied, 2 unknown), row 0 the lowest.
    #[new]
    #[pyo3(signature = (cells, *, resolution, origin))]
    fn new(cells: numpy::PyReadonlyArray2<'_, u8>, resolution: f64, origin: Vec<f64>) -> PyResult<Self> {
        let array = cells.as_array();
        let (height, width) = (array.nrows(), array.ncols());
        let mut values = Vec::with_capacity(width * height);
        for (i, &c) in array.iter().enumerate() {
            values.push(match c {
                0 => Occupancy::Free,
                1 => Occupancy::Occupied,
                2 => Occupancy::Unknown,
                other => {
                    return Err(invalid(format!(
                        "cells[{}, {}]={other} must be 0 (free), 1 (occupied) or 2 (unknown)",
                        i / width,
                        i % width
                    )))
                }
            });
        }
        let grid = nonholo::plan::OccupancyGrid::new(width, height, resolution, pose(origin, "origin")?, values)
            .map_err(to_py)?;
        Ok(OccupancyGrid { inner: grid })
    }

    /// From an image (height, width, channels) u8 with the top row first, as map_server reads it.
    #[staticmethod]
    #[pyo3(signature = (image, *, resolution, origin, occupied_thresh, free_thresh, negate))]
    fn from_image(
        image: numpy::PyReadonlyArray3<'_, u8>,
        resolution: f64,
        origin: Vec<f64>,
        occupied_thresh: f64,
        free_thresh: f64,
        negate: bool,
    ) -> PyResult<Self> {
        let array = image.as_array();
        let (height, width, channels) = array.dim();
        let pixels: Vec<u8> = array.iter().copied().collect();
        let thresholds = Thresholds { occupied: occupied_thresh, free: free_thresh, negate };
        let grid = nonholo::plan::OccupancyGrid::from_image(
            &pixels,
            width,
            height,
            channels,
            resolution,
            pose(origin, "origin")?,
            thresholds,
        )
        .map_err(to_py)?;
        Ok(OccupancyGrid { inner: grid })
    }

    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.resolution()
    }

    #[getter]
    fn origin(&self) -> [f64; 3] {
        let o = self.inner.origin();
        [o.x, o.y, o.theta]
    }

    /// Cell codes (height, width): 0 free, 1 occupied, 2 unknown; row 0 the lowest y.
    fn cells<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<u8>> {
        let g = &self.inner;
        let codes: Vec<u8> = g.cells().iter().map(|&c| c as u8).collect();
        Array2::from_shape_vec((g.height(), g.width()), codes).expect("height rows of width").into_pyarray(py)
    }

    /// The grid with cells within `radius` \[m\] of a blocked cell blocked.
    fn inflated(&self, radius: f64) -> PyResult<OccupancyGrid> {
        Ok(OccupancyGrid { inner: self.inner.inflated(radius).map_err(to_py)? })
    }

    /// The (column, row) of world point (x, y), or None off the map.
    fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        self.inner.cell_of(x, y)
    }

    /// World position of the centre of cell (column, row).
    fn centre_of(&self, column: &Bound<'_, PyAny>, row: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
        let (column, row) = (count("column", column)?, count("row", row)?);
        if column >= self.inner.width() || row >= self.inner.height() {
            return Err(invalid(format!(
                "cell ({column}, {row}) must be inside the {}x{} grid",
                self.inner.width(),
                self.inner.height()
            )));
        }
        Ok(self.inner.centre_of((column, row)))
    }

    /// A* between world points: (points (n, 2) \[m\], cost \[m\], expansions).
    fn astar<'py>(
        &self,
        py: Python<'py>,
        start: Vec<f64>,
        goal: Vec<f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64, usize)> {
        let (start, goal) = (fixed("start", start, "[x, y]")?, fixed("goal", goal, "[x, y]")?);
        let path = py.detach(|| nonholo::plan::astar(&self.inner, start, goal)).map_err(to_py)?;
        let points: Vec<f64> = path.cells.iter().flat_map(|&c| self.inner.centre_of(c)).collect();
        let n = path.cells.len();
        let points = Array2::from_shape_vec((n, 2), points).expect("n rows of 2").into_pyarray(py);
        Ok((points, path.cost_cells * self.inner.resolution(), path.expansions))
    }
}

/// A* on a boolean grid (height, width) of free cells, between (column, row) cells: (cells
/// (n, 2) as (column, row), cost in cells, jump points expanded, cells labelled with their move
/// count to the goal), or None when unreachable.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn astar_cells<'py>(
    py: Python<'py>,
    free: numpy::PyReadonlyArray2<'py, bool>,
    start: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
) -> PyResult<Option<(Bound<'py, numpy::PyArray2<u64>>, f64, usize, usize)>> {
    let (start, goal) = (cell("start", start)?, cell("goal", goal)?);
    let array = free.as_array();
    let (height, width) = (array.nrows(), array.ncols());
    for (name, c) in [("start", start), ("goal", goal)] {
        if c.0 >= width || c.1 >= height {
            return Err(invalid(format!("{name}={c:?} must be a (column, row) inside the {width}x{height} grid")));
        }
        if !array[(c.1, c.0)] {
            return Err(invalid(format!("{name}={c:?} must be a free cell")));
        }
    }
    let cells: std::borrow::Cow<[bool]> = match array.as_slice() {
        Some(slice) => slice.into(),
        None => array.iter().copied().collect::<Vec<bool>>().into(),
    };
    let found = py.detach(|| nonholo::plan::astar::astar_cells(&cells, width, height, start, goal));
    Ok(found.map(|p| {
        let flat: Vec<u64> = p.cells.iter().flat_map(|&(c, r)| [c as u64, r as u64]).collect();
        let n = p.cells.len();
        let cells = Array2::from_shape_vec((n, 2), flat).expect("n rows of 2").into_pyarray(py);
        (cells, p.cost_cells, p.expansions, p.labelled)
    }))
}

/// A* for many queries (n, 4) of (start column, start row, goal column, goal row) on one
/// boolean grid (height, width), in parallel: (costs in cells (n,), NaN when unreachable;
/// expansions (n,)).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn astar_cells_many<'py>(
    py: Python<'py>,
    free: numpy::PyReadonlyArray2<'py, bool>,
    queries: numpy::PyReadonlyArray2<'py, u64>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<u64>>)> {
    let array = free.as_array();
    let (height, width) = (array.nrows(), array.ncols());
    let queries = queries.as_array();
    if queries.ncols() != 4 {
        return Err(invalid(format!("queries has shape {:?}, expected (n, 4)", queries.shape())));
    }
    let mut pairs = Vec::with_capacity(queries.nrows());
    for (i, q) in queries.rows().into_iter().enumerate() {
        let (start, goal) = ((q[0] as usize, q[1] as usize), (q[2] as usize, q[3] as usize));
        for (name, c) in [("start", start), ("goal", goal)] {
            if c.0 >= width || c.1 >= height || !array[(c.1, c.0)] {
                return Err(invalid(format!(
                    "queries[{i}] {name}={c:?} must be a free cell inside the {width}x{height} grid"
                )));
            }
        }
        pairs.push((start, goal));
    }
    let cells: Vec<bool> = array.iter().copied().collect();
    let results = py.detach(|| nonholo::plan::astar::astar_many(&cells, width, height, &pairs));
    let costs: Vec<f64> = results.iter().map(|r| r.0.unwrap_or(f64::NAN)).collect();
    let expansions: Vec<u64> = results.iter().map(|r| r.1 as u64).collect();
    Ok((costs.into_pyarray(py), expansions.into_pyarray(py)))
}

/// The see-think-act navigator.
#[pyclass(module = "nonholo._core")]
struct Navigator {
    inner: Mutex<nav::Navigator>,
}

/// The scenario setting `controller.name` from `gains`, or `default`; `what` says what it must be.
fn setting<T>(gains: &Bound<'_, pyo3::types::PyDict>, name: &str, default: T, what: &str) -> PyResult<T>
where
    T: for<'a, 'py> FromPyObject<'a, 'py>,
{
    match gains.get_item(name)? {
        Some(v) => v.extract().map_err(|_| invalid(format!("controller.{name}={v:?} must be {what}"))),
        None => Ok(default),
    }
}

fn tracker_spec(kind: &str, gains: &Bound<'_, pyo3::types::PyDict>, period: f64) -> PyResult<nav::TrackerSpec> {
    let get = |name: &str, default: f64| setting(gains, name, default, "a number");
    let allowed: &[&str] = match kind {
        "flatness" => &["kpx", "kdx", "kpy", "kdy", "v_min"],
        "pure_pursuit" => &["lookahead", "lookahead_time", "kv"],
        "lqr" => &["q", "r"],
        "kanayama" => &["kx", "ky", "ktheta"],
        "mpc" => &["horizon", "q", "r"],
        other => {
            return Err(invalid(format!(
                "controller.kind='{other}' must be one of 'flatness', 'pure_pursuit', 'lqr', 'kanayama', 'mpc'"
            )))
        }
    };
    for key in gains.keys() {
        let key: String = key.extract()?;
        if !allowed.contains(&key.as_str()) {
            return Err(invalid(format!(
                "controller.{key} is not a setting of '{kind}'; allowed: {}",
                allowed.join(", ")
            )));
        }
    }
    let triple = |name: &str, default: [f64; 3]| setting(gains, name, default, "a list of 3 numbers");
    let pair = |name: &str, default: [f64; 2]| setting(gains, name, default, "a list of 2 numbers");
    Ok(match kind {
        "flatness" => {
            let (zeta, omega_n) = nav::FLATNESS_DAMPING;
            let d = control::FlatnessGains::from_damping(zeta, omega_n).map_err(to_py)?;
            let g = control::FlatnessGains {
                kpx: get("kpx", d.kpx)?,
                kdx: get("kdx", d.kdx)?,
                kpy: get("kpy", d.kpy)?,
                kdy: get("kdy", d.kdy)?,
            };
            nav::TrackerSpec::Flatness(g, get("v_min", control::FlatnessTracker::DEFAULT_V_MIN)?)
        }
        "pure_pursuit" => {
            let d = control::PursuitSettings::default();
            nav::TrackerSpec::PurePursuit(control::PursuitSettings {
                lookahead: get("lookahead", d.lookahead)?,
                lookahead_time: get("lookahead_time", d.lookahead_time)?,
                kv: get("kv", d.kv)?,
            })
        }
        "lqr" => {
            let d = control::LqrWeights::default();
            nav::TrackerSpec::Lqr(control::LqrWeights { q: triple("q", d.q)?, r: pair("r", d.r)?, period })
        }
        "kanayama" => {
            let d = control::KanayamaGains::default();
            nav::TrackerSpec::Kanayama(control::KanayamaGains {
                kx: get("kx", d.kx)?,
                ky: get("ky", d.ky)?,
                ktheta: get("ktheta", d.ktheta)?,
            })
        }
        _ => {
            let d = control::MpcSettings::default();
            let horizon = setting(gains, "horizon", d.horizon, "an integer >= 1")?;
            nav::TrackerSpec::Mpc(control::MpcSettings { horizon, q: triple("q", d.q)?, r: pair("r", d.r)?, ..d })
        }
    })
}

#[pymethods]
impl Navigator {
    #[new]
    #[pyo3(signature = (map, *, start, goal, radius, margin, v_max, omega_max, a_max, omega_dot_max, timing, controller, gains, park, period, input_noise, measurement_noise, seed, replan_deviation, goal_tolerance, max_time, obstacles))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        map: &OccupancyGrid,
        start: Vec<f64>,
        goal: Vec<f64>,
        radius: f64,
        margin: f64,
        v_max: f64,
        omega_max: f64,
        a_max: f64,
        omega_dot_max: f64,
        timing: &str,
        controller: &str,
        gains: &Bound<'_, pyo3::types::PyDict>,
        park: Vec<f64>,
        period: f64,
        input_noise: Vec<f64>,
        measurement_noise: Vec<f64>,
        seed: &Bound<'_, PyAny>,
        replan_deviation: f64,
        goal_tolerance: Vec<f64>,
        max_time: f64,
        obstacles: Vec<[f64; 4]>,
    ) -> PyResult<Self> {
        let limits = Limits { v_max, omega_max, a_max, omega_dot_max, drive: None };
        let [k1, k2, k3] = fixed("park", park, "[k1, k2, k3]")?;
        let (input_noise, measurement_noise) = noises(input_noise, measurement_noise)?;
        let goal_tolerance = fixed("goal_tolerance", goal_tolerance, "[position, heading]")?;
        let config = nav::NavConfig {
            start: pose(start, "start")?,
            goal: pose(goal, "goal")?,
            radius,
            margin,
            limits,
            timing: nav::Timing::ALL.into_iter().find(|t| t.name() == timing).ok_or_else(|| {
                let names: Vec<String> = nav::Timing::ALL.iter().map(|t| format!("'{}'", t.name())).collect();
                invalid(format!("timing='{timing}' must be one of {}", names.join(", ")))
            })?,
            tracker: tracker_spec(controller, gains, period)?,
            park: control::AicardiGains { k1, k2, k3 },
            period,
            input_noise,
            measurement_noise,
            seed: count("seed", seed)? as u64,
            replan_deviation,
            goal_tolerance,
            max_time,
            obstacles: obstacles.into_iter().map(|[t, x, y, radius]| nav::Obstacle { t, x, y, radius }).collect(),
        };
        let navigator = nav::Navigator::new(map.inner.clone(), config).map_err(to_py)?;
        Ok(Navigator { inner: Mutex::new(navigator) })
    }

    /// Steps until time t \[s\] or the end; returns the mode's name.
    fn run_until(&self, py: Python<'_>, t: f64) -> PyResult<&'static str> {
        let mut navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        let navigator: &mut nav::Navigator = &mut navigator;
        Ok(py.detach(|| navigator.run_until(t)).name())
    }

    /// (mode name, time \[s\], failure reason or None).
    fn status(&self) -> PyResult<(&'static str, f64, Option<String>)> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        Ok((navigator.mode().name(), navigator.time(), navigator.failure().map(str::to_owned)))
    }

    /// The record: (steps (n, 11): t, state[4], estimate[4], applied[2]; mode names).
    fn record<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<&'static str>)> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        let steps = navigator.steps();
        let data: Vec<f64> =
            steps.iter().flat_map(|s| [s.t].into_iter().chain(s.state).chain(s.estimate).chain(s.applied)).collect();
        let array = Array2::from_shape_vec((steps.len(), 11), data).expect("n rows of 11").into_pyarray(py);
        Ok((array, steps.iter().map(|s| s.mode.name()).collect()))
    }

    /// The plans: (time \[s\], reason, A* points (n, 2), reference) each.
    #[allow(clippy::type_complexity)]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Vec<(f64, String, Bound<'py, PyArray2<f64>>, Trajectory)>> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        Ok(navigator
            .plans()
            .iter()
            .map(|p| {
                let n = p.grid_path.len();
                let points = Array2::from_shape_vec((n, 2), p.grid_path.iter().flatten().copied().collect())
                    .expect("n rows of 2");
                (p.t, p.reason.clone(), points.into_pyarray(py), Trajectory { inner: (*p.reference).clone() })
            })
            .collect())
    }

    /// Summary numbers of the run: (name, value) pairs.
    fn metrics(&self) -> PyResult<Vec<(&'static str, f64)>> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        let m = navigator.metrics();
        Ok(vec![
            ("time", navigator.time()),
            ("final_position_error", m.final_position_error),
            ("final_heading_error", m.final_heading_error),
            ("driven_length", m.driven_length),
            ("time_tracking", m.time_tracking),
            ("time_parking", m.time_parking),
        ])
    }

    /// The map as it is now, with the obstacles that appeared.
    fn map(&self) -> PyResult<OccupancyGrid> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        Ok(OccupancyGrid { inner: navigator.map().clone() })
    }
}

/// Wraps an angle to [-π, π).
#[pyfunction]
fn wrap_angle(angle: f64) -> PyResult<f64> {
    finite([("angle", angle)])?;
    Ok(nonholo::wrap_angle(angle))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InvalidInputError", py.get_type::<InvalidInputError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    let state = |s: nonholo::flat::FlatState| (s.x, s.y, s.theta, s.v);
    m.add(
        "LECTURE_CASE",
        (state(nonholo::flat::LECTURE_START), state(nonholo::flat::LECTURE_GOAL), nonholo::flat::LECTURE_TF),
    )?;
    m.add("TIMINGS", nav::Timing::ALL.map(|t| t.name()).to_vec())?;
    m.add_class::<Trajectory>()?;
    m.add_class::<DiffDrive>()?;
    m.add_function(wrap_pyfunction!(plan_flat, m)?)?;
    m.add_function(wrap_pyfunction!(unicycle_step, m)?)?;
    m.add_function(wrap_pyfunction!(extended_step, m)?)?;
    m.add_function(wrap_pyfunction!(wrap_angle, m)?)?;
    m.add_class::<Controller>()?;
    m.add_class::<OccupancyGrid>()?;
    m.add_class::<Navigator>()?;
    for f in [
        wrap_pyfunction!(flatness_tracker, m)?,
        wrap_pyfunction!(flatness_gains_from_damping, m)?,
        wrap_pyfunction!(controller_defaults, m)?,
        wrap_pyfunction!(pure_pursuit, m)?,
        wrap_pyfunction!(lqr_tracker, m)?,
        wrap_pyfunction!(kanayama_tracker, m)?,
        wrap_pyfunction!(mpc_tracker, m)?,
        wrap_pyfunction!(posture_regulator, m)?,
        wrap_pyfunction!(posture_lyapunov, m)?,
        wrap_pyfunction!(track_then_park, m)?,
        wrap_pyfunction!(simulate, m)?,
        wrap_pyfunction!(line, m)?,
        wrap_pyfunction!(circle, m)?,
        wrap_pyfunction!(figure_eight, m)?,
        wrap_pyfunction!(astar_cells, m)?,
        wrap_pyfunction!(astar_cells_many, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
