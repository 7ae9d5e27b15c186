//! `nonholo._core`: converts arrays and errors and calls the core; no math of its own. One
//! module per concept of the core.

mod control;
mod convert;
mod maps;
mod model;
mod nav;
mod path;
mod settings;
mod sim;
mod trajectory;
mod value;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InvalidInputError", py.get_type::<convert::InvalidInputError>())?;
    m.add("InfeasibleError", py.get_type::<convert::InfeasibleError>())?;
    let state = |s: nonholo::flat::FlatState| (s.x, s.y, s.theta, s.v);
    m.add(
        "LECTURE_CASE",
        (state(nonholo::flat::LECTURE_START), state(nonholo::flat::LECTURE_GOAL), nonholo::flat::LECTURE_TF),
    )?;
    m.add("TIMINGS", nonholo::nav::Timing::ALL.map(|t| t.name()).to_vec())?;
    m.add("AT_REST", nonholo::robot::AT_REST)?;
    m.add("TRACKERS", control::trackers(py)?)?;
    m.add("PARK_FIELDS", control::park_fields())?;
    m.add_class::<trajectory::Trajectory>()?;
    m.add_class::<path::Path>()?;
    m.add_class::<path::TimeOptimalResult>()?;
    m.add_class::<model::DiffDrive>()?;
    m.add_class::<model::Robot>()?;
    m.add_class::<control::Controller>()?;
    m.add_class::<control::SolverTick>()?;
    m.add_class::<control::TrackerKind>()?;
    m.add_class::<settings::Field>()?;
    m.add_class::<maps::OccupancyGrid>()?;
    m.add_class::<nav::Navigator>()?;
    m.add_class::<nav::TrackerSpec>()?;
    m.add_class::<value::StateGrid>()?;
    m.add_class::<value::ValueFunction>()?;
    m.add_class::<value::SolveReport>()?;
    for f in [
        wrap_pyfunction!(trajectory::plan_flat, m)?,
        wrap_pyfunction!(trajectory::line, m)?,
        wrap_pyfunction!(trajectory::circle, m)?,
        wrap_pyfunction!(trajectory::figure_eight, m)?,
        wrap_pyfunction!(path::waypoint_path, m)?,
        wrap_pyfunction!(path::curvature_path, m)?,
        wrap_pyfunction!(path::line_path, m)?,
        wrap_pyfunction!(path::arc_path, m)?,
        wrap_pyfunction!(path::clothoid_path, m)?,
        wrap_pyfunction!(path::plan_path, m)?,
        wrap_pyfunction!(model::unicycle_step, m)?,
        wrap_pyfunction!(model::extended_step, m)?,
        wrap_pyfunction!(model::wrap_angle, m)?,
        wrap_pyfunction!(control::tracker, m)?,
        wrap_pyfunction!(control::flatness_gains_from_damping, m)?,
        wrap_pyfunction!(control::posture_regulator, m)?,
        wrap_pyfunction!(control::posture_lyapunov, m)?,
        wrap_pyfunction!(control::track_then_park, m)?,
        wrap_pyfunction!(value::reach_avoid, m)?,
        wrap_pyfunction!(value::avoid, m)?,
        wrap_pyfunction!(value::minimum_time, m)?,
        wrap_pyfunction!(value::value_controller, m)?,
        wrap_pyfunction!(value::safety_filter, m)?,
        wrap_pyfunction!(sim::simulate, m)?,
        wrap_pyfunction!(sim::simulate_many, m)?,
        wrap_pyfunction!(maps::load_map, m)?,
        wrap_pyfunction!(maps::astar_cells, m)?,
        wrap_pyfunction!(maps::astar_cells_many, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
