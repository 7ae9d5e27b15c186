//! The see-think-act navigator.

use std::sync::Mutex;

use nonholo::{control, nav};
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{count, fixed, invalid, noise, pose, rows, to_py};
use crate::maps::OccupancyGrid;
use crate::model::Robot;
use crate::trajectory::Trajectory;

/// The see-think-act navigator.
#[pyclass(module = "nonholo._core")]
pub struct Navigator {
    inner: Mutex<nav::Navigator>,
}

/// The scenario setting `controller.name` from `gains`, or `default`; `what` says what it must be.
fn setting<T>(gains: &Bound<'_, PyDict>, name: &str, default: T, what: &str) -> PyResult<T>
where
    T: for<'a, 'py> FromPyObject<'a, 'py>,
{
    match gains.get_item(name)? {
        Some(v) => v.extract().map_err(|_| invalid(format!("controller.{name}={v:?} must be {what}"))),
        None => Ok(default),
    }
}

fn tracker_spec(kind: &str, gains: &Bound<'_, PyDict>, period: f64) -> PyResult<nav::TrackerSpec> {
    let get = |name: &str, default: f64| setting(gains, name, default, "a number");
    let allowed: &[&str] = match kind {
        "flatness" => &["kpx", "kdx", "kpy", "kdy"],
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
            nav::TrackerSpec::Flatness(g)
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
    #[pyo3(signature = (map, *, start, goal, robot, margin, timing, controller, gains, park, period, input_noise, measurement_noise, seed, replan_deviation, goal_tolerance, max_time, obstacles))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        map: &OccupancyGrid,
        start: Vec<f64>,
        goal: Vec<f64>,
        robot: &Robot,
        margin: f64,
        timing: &str,
        controller: &str,
        gains: &Bound<'_, PyDict>,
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
        let [k1, k2, k3] = fixed("park", park, "[k1, k2, k3]")?;
        let config = nav::NavConfig {
            start: pose(start, "start")?,
            goal: pose(goal, "goal")?,
            robot: robot.inner,
            margin,
            timing: nav::Timing::ALL.into_iter().find(|t| t.name() == timing).ok_or_else(|| {
                let names: Vec<String> = nav::Timing::ALL.iter().map(|t| format!("'{}'", t.name())).collect();
                invalid(format!("timing='{timing}' must be one of {}", names.join(", ")))
            })?,
            tracker: tracker_spec(controller, gains, period)?,
            park: control::AicardiGains { k1, k2, k3 },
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
        let mut navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        let navigator: &mut nav::Navigator = &mut navigator;
        Ok(py.detach(|| navigator.run_until(t)).name())
    }

    /// (mode name, time \[s\], failure reason or None).
    fn status(&self) -> PyResult<(&'static str, f64, Option<String>)> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        Ok((navigator.mode().name(), navigator.time(), navigator.failure().map(str::to_owned)))
    }

    /// The record, named: t (n,), states, estimates (n, 4), commands, limited, applied (n, 2),
    /// modes (n,).
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        let steps = navigator.steps();
        let column = |f: &dyn Fn(&nav::NavStep) -> Vec<f64>, width| rows(py, width, steps.iter().flat_map(f).collect());
        let out = PyDict::new(py);
        out.set_item("t", steps.iter().map(|s| s.t).collect::<Vec<_>>().into_pyarray(py))?;
        out.set_item("states", column(&|s| s.state.to_vec(), 4))?;
        out.set_item("estimates", column(&|s| s.estimate.to_vec(), 4))?;
        out.set_item("commands", column(&|s| s.command.to_vec(), 2))?;
        out.set_item("limited", column(&|s| s.limited.to_vec(), 2))?;
        out.set_item("applied", column(&|s| s.applied.to_vec(), 2))?;
        out.set_item("modes", steps.iter().map(|s| s.mode.name()).collect::<Vec<_>>())?;
        Ok(out)
    }

    /// The plans: (time \[s\], reason, A* points (n, 2), reference) each.
    #[allow(clippy::type_complexity)]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Vec<(f64, String, Bound<'py, PyArray2<f64>>, Trajectory)>> {
        let navigator = self.inner.lock().map_err(|_| invalid("the navigator is unusable after a panic".into()))?;
        Ok(navigator
            .plans()
            .iter()
            .map(|p| {
                let points = rows(py, 2, p.grid_path.iter().flatten().copied().collect());
                (p.t, p.reason.clone(), points, Trajectory { inner: (*p.reference).clone() })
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
