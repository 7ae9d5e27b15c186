//! Geometric paths (waypoint splines, curvature paths, planned paths) and their time scaling.

use std::sync::Arc;

use nonholo::path::{CurvaturePath, SplinePath};
use nonholo::timing::{
    time_optimal_under, Constraint, Hold, LateralAccelerationBound, OptimalOptions, TimeOptimal, UniformLaw,
};
use nonholo::{ArcLength, PathTrajectory};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert::{count, fixed, invalid, rows, slice, to_py};
use crate::maps::OccupancyGrid;
use crate::model::Robot;
use crate::trajectory::Trajectory;

/// A geometric path: a curve in the plane with its heading.
#[pyclass(module = "nonholo._core", frozen)]
pub struct Path {
    pub inner: Arc<dyn nonholo::Path>,
    /// The same path as a curvature path, which composes with others.
    curvature: Option<Arc<CurvaturePath>>,
}

impl Path {
    pub fn of(inner: Arc<dyn nonholo::Path>) -> Self {
        Path { inner, curvature: None }
    }

    fn of_curvature(path: CurvaturePath) -> Self {
        let path = Arc::new(path);
        Path { inner: path.clone(), curvature: Some(path) }
    }
}

#[pymethods]
impl Path {
    /// Length \[m\].
    #[getter]
    fn length(&self) -> f64 {
        ArcLength::new(self.inner.as_ref()).length()
    }

    /// Whether the path composes with others (a curvature path).
    #[getter]
    fn composable(&self) -> bool {
        self.curvature.is_some()
    }

    /// The geometry at arc lengths `s` \[m\] (each in [0, length]): array (n, 6) with columns
    /// s, x, y, θ, κ, dκ/ds.
    fn geometry<'py>(&self, py: Python<'py>, s: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = slice(&s, "s")?;
        let path = self.inner.as_ref();
        let data = py
            .detach(|| {
                let table = ArcLength::new(path);
                let length = table.length();
                let mut data = Vec::with_capacity(6 * s.len());
                for (i, &s) in s.iter().enumerate() {
                    let name = format!("s[{i}]");
                    nonholo::error::finite(&name, s)?;
                    let slack = 1e-9 * length.max(1.0);
                    if !(-slack..=length + slack).contains(&s) {
                        return Err(nonholo::Error::invalid(name, s, format!("in [0, {length:?}] [m]")));
                    }
                    let p = path.point(table.u_at(path, s));
                    let [kappa, dkappa_ds] = p.rates().curvature();
                    data.extend([s, p.x, p.y, p.theta, kappa, dkappa_ds]);
                }
                Ok(data)
            })
            .map_err(to_py)?;
        Ok(rows(py, 6, data))
    }

    /// This curvature path followed by `next`, which continues from its end pose.
    fn then(&self, next: &Path) -> PyResult<Path> {
        match (&self.curvature, &next.curvature) {
            (Some(first), Some(second)) => Ok(Path::of_curvature(first.then(second).map_err(to_py)?)),
            _ => Err(invalid(
                "only curvature paths (lines, arcs, clothoids, curvature tables) compose: a spline or a planned \
                 path has no end it can be continued from"
                    .into(),
            )),
        }
    }

    /// The path at the constant speed length/duration.
    fn uniform(&self, duration: f64) -> PyResult<Trajectory> {
        let law = UniformLaw::new(self.inner.clone(), duration).map_err(to_py)?;
        Ok(Trajectory { inner: Arc::new(PathTrajectory::new(self.inner.clone(), Arc::new(law))) })
    }

    /// The time-optimal law on the path within the robot's bounds (and |V·ω| ≤ a_lat_max)
    /// from v_start to v_end [m/s]; hold is "everywhere" or "knots".
    #[pyo3(signature = (robot, *, v_start, v_end, grid, hold, rounds, tolerance, slow_start, a_lat_max))]
    #[allow(clippy::too_many_arguments)]
    fn time_optimal(
        &self,
        py: Python<'_>,
        robot: &Robot,
        v_start: f64,
        v_end: f64,
        grid: &Bound<'_, PyAny>,
        hold: &str,
        rounds: &Bound<'_, PyAny>,
        tolerance: f64,
        slow_start: bool,
        a_lat_max: f64,
    ) -> PyResult<TimeOptimalResult> {
        let hold = match hold {
            "everywhere" => Hold::Everywhere,
            "knots" => Hold::AtKnots,
            other => return Err(invalid(format!("hold='{other}' must be one of 'everywhere', 'knots'"))),
        };
        let options = OptimalOptions {
            grid: count("grid", grid)?,
            rounds: count("rounds", rounds)?,
            hold,
            tolerance,
            slow_start,
            ..Default::default()
        };
        let (robot, path) = (robot.inner, self.inner.clone());
        let result = py
            .detach(|| {
                robot.validate()?;
                nonholo::error::positive("v_max", robot.v_max, "m/s")?;
                let mut constraints = nonholo::timing::constraint::robot_constraints(&robot);
                if a_lat_max != f64::INFINITY {
                    constraints.push(Box::new(LateralAccelerationBound::new(a_lat_max)?));
                }
                let constraints: Vec<&dyn Constraint> = constraints.iter().map(|c| c.as_ref()).collect();
                time_optimal_under(path.as_ref(), &constraints, v_start, v_end, options)
            })
            .map_err(to_py)?;
        Ok(TimeOptimalResult { path: self.inner.clone(), result })
    }
}

/// A time-optimal law and how it was found; the arrays are made when asked for.
#[pyclass(module = "nonholo._core", frozen)]
pub struct TimeOptimalResult {
    path: Arc<dyn nonholo::Path>,
    result: TimeOptimal,
}

#[pymethods]
impl TimeOptimalResult {
    /// The reference on the path under the law.
    #[getter]
    fn trajectory(&self) -> Trajectory {
        Trajectory { inner: Arc::new(PathTrajectory::new(self.path.clone(), Arc::new(self.result.law.clone()))) }
    }

    /// Times of the grid knots \[s\].
    #[getter]
    fn knot_times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.result.law.knot_times().to_vec().into_pyarray(py)
    }

    /// V at the knots [m/s].
    #[getter]
    fn speed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.result.speed.clone().into_pyarray(py)
    }

    /// Arc length at the knots \[m\].
    #[getter]
    fn arc_length<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (path, knots) = (self.path.as_ref(), self.result.law.knots());
        let arc = py.detach(|| {
            let table = ArcLength::new(path);
            knots.iter().map(|&u| table.s_at(path, u)).collect::<Vec<f64>>()
        });
        arc.into_pyarray(py)
    }

    /// The bound active at each knot.
    #[getter]
    fn active(&self) -> Vec<&'static str> {
        self.result.active.clone()
    }

    /// None when every bound holds at every instant; else why only at the knots.
    #[getter]
    fn caveat(&self) -> Option<String> {
        self.result.caveat.clone()
    }

    /// Rounds of grid refinement.
    #[getter]
    fn refinements(&self) -> usize {
        self.result.refinements
    }

    /// Wall time of the native computation \[s\].
    #[getter]
    fn compute_time(&self) -> f64 {
        self.result.elapsed.as_secs_f64()
    }
}

const POSE: &str = "[x, y, theta]";

/// A C² spline through (x, y) `points` \[m\], each end along its heading \[rad\] or free (None).
#[pyfunction]
#[pyo3(signature = (points, start_heading, goal_heading))]
pub fn waypoint_path(points: Vec<Vec<f64>>, start_heading: Option<f64>, goal_heading: Option<f64>) -> PyResult<Path> {
    let points = points
        .into_iter()
        .enumerate()
        .map(|(i, p)| fixed::<2>(&format!("points[{i}]"), p, "[x, y]"))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(Path::of(Arc::new(SplinePath::new(points, start_heading, goal_heading).map_err(to_py)?)))
}

/// The path from `start` with curvature `kappa` [1/m] at arc lengths `s` \[m\], linear between.
#[pyfunction]
pub fn curvature_path(s: Vec<f64>, kappa: Vec<f64>, start: Vec<f64>) -> PyResult<Path> {
    let start = fixed::<3>("start", start, POSE)?;
    Ok(Path::of_curvature(CurvaturePath::from_table(start, &s, &kappa).map_err(to_py)?))
}

/// A straight line of `length` \[m\] from `start`.
#[pyfunction]
pub fn line_path(start: Vec<f64>, length: f64) -> PyResult<Path> {
    Ok(Path::of_curvature(CurvaturePath::line(fixed::<3>("start", start, POSE)?, length).map_err(to_py)?))
}

/// A circular arc of `radius` \[m\] turning by `angle` \[rad\] (> 0 left) from `start`.
#[pyfunction]
pub fn arc_path(start: Vec<f64>, radius: f64, angle: f64) -> PyResult<Path> {
    Ok(Path::of_curvature(CurvaturePath::arc(fixed::<3>("start", start, POSE)?, radius, angle).map_err(to_py)?))
}

/// A clothoid of `length` \[m\], curvature linear from `kappa_start` to `kappa_end` [1/m].
#[pyfunction]
pub fn clothoid_path(start: Vec<f64>, length: f64, kappa_start: f64, kappa_end: f64) -> PyResult<Path> {
    let start = fixed::<3>("start", start, POSE)?;
    Ok(Path::of_curvature(CurvaturePath::clothoid(start, length, kappa_start, kappa_end).map_err(to_py)?))
}

/// A smooth collision-free path on `grid` between two poses, `clearance` \[m\] from obstacles.
#[pyfunction]
pub fn plan_path(
    py: Python<'_>,
    grid: &OccupancyGrid,
    start: Vec<f64>,
    goal: Vec<f64>,
    clearance: f64,
) -> PyResult<Path> {
    let (start, goal) = (fixed::<3>("start", start, POSE)?, fixed::<3>("goal", goal, POSE)?);
    let path = py.detach(|| nonholo::plan::plan_path(&grid.inner, start, goal, clearance)).map_err(to_py)?;
    Ok(Path::of(Arc::new(path)))
}
