//! The kinematic models, the differential drive and the robot.

use nonholo::model;
use pyo3::prelude::*;

use crate::convert::{finite, finite_each, fixed, invalid, to_py};

pub fn checked_step(dt: f64, state: &[f64], input: &[f64]) -> PyResult<()> {
    nonholo::error::positive("dt", dt, "s").map_err(to_py)?;
    finite_each("state", state)?;
    finite_each("input", input)
}

/// One unicycle step of `dt` \[s\] from [x, y, θ] under constant [V, ω]; method 'exact' or 'rk4'.
#[pyfunction]
#[pyo3(signature = (state, input, dt, *, method = "exact"))]
pub fn unicycle_step(state: Vec<f64>, input: Vec<f64>, dt: f64, method: &str) -> PyResult<[f64; 3]> {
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
pub fn extended_step(state: Vec<f64>, input: Vec<f64>, dt: f64, method: &str) -> PyResult<[f64; 4]> {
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
#[derive(Clone)]
pub struct DiffDrive {
    pub inner: nonholo::DiffDrive,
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
        Ok(nonholo::Robot::wheels_only(self.inner).saturate([v, omega]))
    }

    pub fn __repr__(&self) -> String {
        format!(
            "DiffDrive(wheel_radius={:?}, track_width={:?}, wheel_speed_max={:?})",
            self.inner.wheel_radius(),
            self.inner.track_width(),
            self.inner.wheel_speed_max()
        )
    }
}

/// A robot: its bounds on V [m/s], ω [rad/s], a [m/s²] and ω̇ [rad/s²] (inf: none), its
/// differential drive (None: no wheel limit) and its radius \[m\]. Defaults are the core's.
#[pyclass(module = "nonholo._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Robot {
    pub inner: nonholo::Robot,
}

#[pymethods]
impl Robot {
    #[new]
    #[pyo3(signature = (*, v_max = None, omega_max = None, a_max = None, omega_dot_max = None, radius = None, drive = None))]
    fn new(
        v_max: Option<f64>,
        omega_max: Option<f64>,
        a_max: Option<f64>,
        omega_dot_max: Option<f64>,
        radius: Option<f64>,
        drive: Option<PyRef<'_, DiffDrive>>,
    ) -> PyResult<Self> {
        let inner = nonholo::Robot { drive: drive.map(|d| d.inner), ..nonholo::Robot::default() };
        Robot { inner }.replace(v_max, omega_max, a_max, omega_dot_max, radius)
    }

    #[getter]
    fn v_max(&self) -> f64 {
        self.inner.v_max
    }

    #[getter]
    fn omega_max(&self) -> f64 {
        self.inner.omega_max
    }

    #[getter]
    fn a_max(&self) -> f64 {
        self.inner.a_max
    }

    #[getter]
    fn omega_dot_max(&self) -> f64 {
        self.inner.omega_dot_max
    }

    #[getter]
    fn radius(&self) -> f64 {
        self.inner.radius
    }

    #[getter]
    fn drive(&self) -> Option<DiffDrive> {
        self.inner.drive.map(|inner| DiffDrive { inner })
    }

    /// The same robot with the given bounds or radius changed (its drive kept).
    #[pyo3(signature = (*, v_max = None, omega_max = None, a_max = None, omega_dot_max = None, radius = None))]
    fn replace(
        &self,
        v_max: Option<f64>,
        omega_max: Option<f64>,
        a_max: Option<f64>,
        omega_dot_max: Option<f64>,
        radius: Option<f64>,
    ) -> PyResult<Self> {
        let r = self.inner;
        let inner = nonholo::Robot {
            v_max: v_max.unwrap_or(r.v_max),
            omega_max: omega_max.unwrap_or(r.omega_max),
            a_max: a_max.unwrap_or(r.a_max),
            omega_dot_max: omega_dot_max.unwrap_or(r.omega_dot_max),
            radius: radius.unwrap_or(r.radius),
            drive: r.drive,
        };
        inner.validate().map_err(to_py)?;
        Ok(Robot { inner })
    }

    /// (V, ω) scaled by one factor into the speed, turn and wheel bounds (curvature kept).
    fn saturate(&self, v: f64, omega: f64) -> PyResult<[f64; 2]> {
        finite([("v", v), ("omega", omega)])?;
        Ok(self.inner.saturate([v, omega]))
    }

    /// What the actuators make of `command` (V, ω) one period `dt` \[s\] after `previous`:
    /// within every bound, the rates included.
    fn limit(&self, command: Vec<f64>, previous: Vec<f64>, dt: f64) -> PyResult<[f64; 2]> {
        let command: [f64; 2] = fixed("command", command, "[v, omega]")?;
        let previous: [f64; 2] = fixed("previous", previous, "[v, omega]")?;
        finite_each("command", &command)?;
        finite_each("previous", &previous)?;
        nonholo::error::positive("dt", dt, "s").map_err(to_py)?;
        Ok(self.inner.limit(command, previous, dt))
    }

    pub fn __repr__(&self) -> String {
        let r = &self.inner;
        let drive = self.drive().map_or("None".to_owned(), |d| d.__repr__());
        format!(
            "Robot(v_max={:?}, omega_max={:?}, a_max={:?}, omega_dot_max={:?}, radius={:?}, drive={drive})",
            r.v_max, r.omega_max, r.a_max, r.omega_dot_max, r.radius
        )
    }
}

/// Wraps an angle to [-π, π).
#[pyfunction]
pub fn wrap_angle(angle: f64) -> PyResult<f64> {
    finite([("angle", angle)])?;
    Ok(nonholo::wrap_angle(angle))
}
