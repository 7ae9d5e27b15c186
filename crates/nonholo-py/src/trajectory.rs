//! Time-parameterized references: flat plans, primitives, timing laws.

use std::sync::Arc;

use nonholo::flat::{self, Basis, FlatOptions, FlatState};
use nonholo::timing::{LectureRescaling, UniformLaw};
use nonholo::{ArcLength, PathTrajectory, Trajectory as _};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert::{count, fixed, invalid, rows, samples_to_array, slice, to_py, ArrayPair};
use crate::model::DiffDrive;
use crate::path::Path;

/// A time-parameterized reference: a geometric path composed with a timing law.
#[pyclass(module = "nonholo._core", frozen)]
pub struct Trajectory {
    pub inner: Arc<PathTrajectory>,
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

    /// The geometric path.
    #[getter]
    fn path(&self) -> Path {
        Path::of(self.inner.path().clone())
    }

    /// Samples at the times `t` \[s\] (each in [0, duration]): array (n, 14) with columns
    /// t, x, y, θ, V, ω, a, ω̇, κ, dκ/ds, ẋ, ẏ, ẍ, ÿ.
    fn sample<'py>(&self, py: Python<'py>, t: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let times = slice(&t, "t")?;
        let samples = py.detach(|| self.inner.sample_checked(times)).map_err(to_py)?;
        Ok(samples_to_array(py, &samples))
    }

    /// Samples at 0, dt, 2dt, … and the final time: array (n, 14).
    fn table<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let samples = py.detach(|| self.inner.table(dt)).map_err(to_py)?;
        Ok(samples_to_array(py, &samples))
    }

    /// The same path under the lecture's rescaling to |V| ≤ v_max, |ω| ≤ omega_max, and the
    /// wheels of `drive` (if given) within their limit.
    #[pyo3(signature = (*, v_max, omega_max, grid, drive = None))]
    fn rescaled(
        &self,
        py: Python<'_>,
        v_max: f64,
        omega_max: f64,
        grid: &Bound<'_, PyAny>,
        drive: Option<PyRef<'_, DiffDrive>>,
    ) -> PyResult<Trajectory> {
        let grid = count("grid", grid)?;
        let (path, law) = (self.inner.path().clone(), self.inner.law().clone());
        let drive = drive.map(|d| d.inner);
        let law = py.detach(|| LectureRescaling::new(path, law, v_max, omega_max, drive, grid)).map_err(to_py)?;
        Ok(Trajectory { inner: Arc::new(self.inner.with_law(Arc::new(law))) })
    }

    /// The same path at the constant speed L/duration.
    fn uniform(&self, duration: f64) -> PyResult<Trajectory> {
        let law = UniformLaw::new(self.inner.path().clone(), duration).map_err(to_py)?;
        Ok(Trajectory { inner: Arc::new(self.inner.with_law(Arc::new(law))) })
    }

    /// Open-loop run by RK4 at step ≤ dt of the reference's inputs through a model:
    /// 'unicycle' integrates (V, ω), states [x, y, θ]; 'extended' integrates (a, ω), states
    /// [x, y, θ, V]. Returns (times (n,), states (n, 3 or 4)).
    #[pyo3(signature = (dt, *, model = "unicycle"))]
    fn open_loop<'py>(&self, py: Python<'py>, dt: f64, model: &str) -> PyResult<ArrayPair<'py>> {
        let (times, states, width) = match model {
            "unicycle" => {
                let (t, s) = py.detach(|| nonholo::sim::open_loop_unicycle(self.inner.as_ref(), dt)).map_err(to_py)?;
                (t, s.into_iter().flatten().collect::<Vec<f64>>(), 3)
            }
            "extended" => {
                let (t, s) = py.detach(|| nonholo::sim::open_loop_extended(self.inner.as_ref(), dt)).map_err(to_py)?;
                (t, s.into_iter().flatten().collect::<Vec<f64>>(), 4)
            }
            other => return Err(invalid(format!("model='{other}' must be one of 'unicycle', 'extended'"))),
        };
        Ok((times.into_pyarray(py), rows(py, width, states)))
    }
}

/// Plans a flat trajectory from `start` to `goal` ([x, y, θ, V] each) arriving at `tf` \[s\].
#[pyfunction]
#[pyo3(signature = (start, goal, tf, *, basis = "auto", rest_acceleration = None))]
pub fn plan_flat(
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
    Ok(Trajectory { inner: Arc::new(PathTrajectory::from_flat(plan)) })
}

fn constant_speed(path: impl nonholo::Path + 'static, speed: f64) -> PyResult<Trajectory> {
    nonholo::error::magnitude("speed", speed, "m/s").map_err(to_py)?;
    let (u0, u1) = path.domain();
    let law = nonholo::PhaseProfile::new(vec![u0, u1], &[speed, speed]).map_err(to_py)?;
    Ok(Trajectory { inner: Arc::new(PathTrajectory::new(Arc::new(path), Arc::new(law))) })
}

/// A straight line from (x, y) along θ, `length` \[m\] at `speed` [m/s].
#[pyfunction]
#[pyo3(signature = (x, y, theta, *, length, speed))]
pub fn line(x: f64, y: f64, theta: f64, length: f64, speed: f64) -> PyResult<Trajectory> {
    constant_speed(nonholo::path::Segment::new(x, y, theta, length).map_err(to_py)?, speed)
}

/// A counter-clockwise circle about (cx, cy) starting at its lowest point, `laps` times.
#[pyfunction]
#[pyo3(signature = (cx, cy, *, radius, speed, laps))]
pub fn circle(cx: f64, cy: f64, radius: f64, speed: f64, laps: f64) -> PyResult<Trajectory> {
    let sweep = 2.0 * std::f64::consts::PI * nonholo::error::positive("laps", laps, "").map_err(to_py)?;
    let arc = nonholo::path::CircularArc::new([cx, cy], radius, -std::f64::consts::FRAC_PI_2, sweep).map_err(to_py)?;
    constant_speed(arc, speed)
}

/// A figure eight of half-width `size` \[m\] about (cx, cy), one lap in `period` \[s\].
#[pyfunction]
#[pyo3(signature = (cx, cy, *, size, period, laps))]
pub fn figure_eight(cx: f64, cy: f64, size: f64, period: f64, laps: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let path = nonholo::path::FigureEight::new([cx, cy], size, period, count("laps", laps)?).map_err(to_py)?;
    let law = nonholo::timing::Identity::new(nonholo::Path::domain(&path));
    Ok(Trajectory { inner: Arc::new(PathTrajectory::new(Arc::new(path), Arc::new(law))) })
}
