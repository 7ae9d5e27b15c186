//! Python values to the core's types, and the core's errors to Python exceptions.

use nonholo::control::SolverTick;
use nonholo::sim::Noise;
use nonholo::{Pose, Sample};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

create_exception!(nonholo, InvalidInputError, PyValueError, "A parameter is outside what the call allows.");
create_exception!(nonholo, InfeasibleError, PyRuntimeError, "The input is valid but the problem has no answer.");

/// The core's error as a Python exception; an invalid input carries its parts as the
/// attributes `field`, `value` and `allowed`, so that a caller can name the field its own way.
pub fn to_py(error: nonholo::Error) -> PyErr {
    let message = error.to_string();
    match error {
        nonholo::Error::InvalidInput { name, value, allowed } => Python::attach(|py| {
            let exception = InvalidInputError::new_err(message);
            let instance = exception.value(py);
            let parts = [("field", name), ("value", value), ("allowed", allowed)];
            match parts.into_iter().try_for_each(|(key, part)| instance.setattr(key, part)) {
                Ok(()) => exception,
                Err(failure) => failure,
            }
        }),
        nonholo::Error::Infeasible(_) => InfeasibleError::new_err(message),
        nonholo::Error::File(_) => InvalidInputError::new_err(message),
    }
}

pub fn invalid(message: String) -> PyErr {
    InvalidInputError::new_err(message)
}

/// A count or an index: a Python integer ≥ 0, or an error naming the parameter.
pub fn count(name: &str, value: &Bound<'_, PyAny>) -> PyResult<usize> {
    value.extract::<usize>().map_err(|_| {
        let too_large = value.is_instance_of::<pyo3::types::PyInt>() && value.gt(0).unwrap_or(false);
        let allowed = if too_large { format!("<= {}", usize::MAX) } else { "an integer >= 0".into() };
        invalid(format!("{name}={value:?} must be {allowed}"))
    })
}

/// A grid cell: (column, row) integers ≥ 0, or an error naming the parameter.
pub fn cell(name: &str, value: &Bound<'_, PyAny>) -> PyResult<(usize, usize)> {
    value.extract().map_err(|_| invalid(format!("{name}={value:?} must be a (column, row) of integers >= 0")))
}

/// Arguments that must be finite, each named in the error.
pub fn finite<const N: usize>(values: [(&str, f64); N]) -> PyResult<()> {
    values.into_iter().try_for_each(|(name, value)| nonholo::error::finite(name, value).map(drop).map_err(to_py))
}

/// The elements of `values` must be finite; the error names `name[i]`.
pub fn finite_each(name: &str, values: &[f64]) -> PyResult<()> {
    nonholo::error::finite_each(name, values).map_err(to_py)
}

/// A fixed-size vector from a sequence, or an error naming the parameter and the layout.
pub fn fixed<const N: usize>(name: &str, values: Vec<f64>, layout: &str) -> PyResult<[f64; N]> {
    let count = values.len();
    let noun = if count == 1 { "value" } else { "values" };
    values.try_into().map_err(|_| invalid(format!("{name} has {count} {noun}, expected {N}: {layout}")))
}

/// The input and measurement noise from deviations (σ_V, σ_ω) and (σ_x, σ_y, σ_θ, σ_V).
pub fn noise(input: Vec<f64>, measurement: Vec<f64>) -> PyResult<Noise> {
    Ok(Noise {
        input: fixed("input_noise", input, "[sigma_v, sigma_omega]")?,
        measurement: fixed("measurement_noise", measurement, "[sigma_x, sigma_y, sigma_theta, sigma_v]")?,
    })
}

/// A pose [x, y, θ] from a sequence of three finite numbers, or an error naming it.
pub fn pose(values: Vec<f64>, name: &str) -> PyResult<Pose> {
    let [x, y, theta] = fixed(name, values, "[x, y, theta]")?;
    finite_each(name, &[x, y, theta])?;
    Ok(Pose::new(x, y, theta))
}

/// The repr of a Python value cut to 60 characters, for an error message.
pub fn shown(value: &Bound<'_, PyAny>) -> String {
    let text = value.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    if text.chars().count() <= 60 {
        text
    } else {
        text.chars().take(57).chain("...".chars()).collect()
    }
}

/// A finite real number (an int or a float, not a bool); the error names `name()`, which is
/// only made for an error.
pub fn real(name: impl Fn() -> String, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    let number = if value.is_instance_of::<pyo3::types::PyBool>() { None } else { value.extract::<f64>().ok() };
    match number {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(to_py(nonholo::Error::invalid(name(), v, "finite"))),
        None => Err(invalid(format!("{}={} must be a number", name(), shown(value)))),
    }
}

/// The elements of a float64 array are finite; the error names the first that is not by its
/// index, `name[i, j]` (the name is only made for an error).
pub fn finite_array<D: numpy::ndarray::Dimension>(
    name: &str,
    array: &numpy::ndarray::ArrayView<'_, f64, D>,
) -> PyResult<()> {
    let Some(flat) = array.iter().position(|v| !v.is_finite()) else { return Ok(()) };
    let value = array.iter().nth(flat).copied().unwrap_or(f64::NAN);
    // The index of the flat position in row-major order.
    let mut rest = flat;
    let mut index: Vec<String> = array
        .shape()
        .iter()
        .rev()
        .map(|&n| {
            let i = rest % n;
            rest /= n;
            i.to_string()
        })
        .collect();
    index.reverse();
    Err(to_py(nonholo::Error::invalid(format!("{name}[{}]", index.join(", ")), value, "finite")))
}

/// A state [x, y, θ, V] of finite numbers from a tuple, a list or a float64 array, read in
/// place (the controllers' tick).
pub fn state4<'py>(value: &Bound<'py, PyAny>) -> PyResult<[f64; 4]> {
    const NAME: &str = "state";
    let wrong_length = |n: usize| {
        let noun = if n == 1 { "value" } else { "values" };
        invalid(format!("{NAME} has {n} {noun}, expected 4: [x, y, theta, v]"))
    };
    let four = |len: usize, get: &dyn Fn(usize) -> PyResult<Bound<'py, PyAny>>| -> PyResult<[f64; 4]> {
        if len != 4 {
            return Err(wrong_length(len));
        }
        let item = |i: usize| real(|| format!("{NAME}[{i}]"), &get(i)?);
        Ok([item(0)?, item(1)?, item(2)?, item(3)?])
    };
    if let Ok(tuple) = value.cast::<pyo3::types::PyTuple>() {
        return four(tuple.len(), &|i| tuple.get_item(i));
    }
    if let Ok(list) = value.cast::<pyo3::types::PyList>() {
        return four(list.len(), &|i| list.get_item(i));
    }
    if let Ok(array) = value.extract::<numpy::PyReadonlyArray1<'_, f64>>() {
        let values = array.as_slice().map_err(|_| invalid(format!("{NAME} must be a contiguous float64 array")))?;
        let state: [f64; 4] = values.try_into().map_err(|_| wrong_length(values.len()))?;
        finite_each(NAME, &state)?;
        return Ok(state);
    }
    let values: Vec<Bound<'py, PyAny>> = value
        .try_iter()
        .and_then(|items| items.collect::<PyResult<Vec<_>>>())
        .map_err(|_| invalid(format!("{NAME}={} must be a sequence of numbers", shown(value))))?;
    four(values.len(), &|i| Ok(values[i].clone()))
}

/// The values of a 1-D float64 array, which must be contiguous.
pub fn slice<'a>(array: &'a numpy::PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    array.as_slice().map_err(|_| invalid(format!("{name} must be a contiguous 1-D float64 array")))
}

/// A 1-D and a 2-D array (times and states, values and coordinates).
pub type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// One array (n, N) of a field of N values of each of `items` (a state, a command).
pub fn column<'py, T, const N: usize>(
    py: Python<'py>,
    items: &[T],
    field: impl Fn(&T) -> [f64; N],
) -> Bound<'py, PyArray2<f64>> {
    rows(py, N, items.iter().flat_map(field).collect())
}

/// Rows of `width` values as a (n, width) array.
pub fn rows<'py>(py: Python<'py>, width: usize, data: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
    let n = data.len() / width;
    Array2::from_shape_vec((n, width), data).expect("whole rows").into_pyarray(py)
}

/// The optimization of each period of a run, as columns of `out`: solver_failed (bool),
/// solver_status (the QP's status, "" where none ran) and solver_iterations.
pub fn solver_columns(
    out: &Bound<'_, PyDict>,
    ticks: impl Iterator<Item = Option<SolverTick>> + Clone,
) -> PyResult<()> {
    out.set_item("solver_failed", ticks.clone().map(SolverTick::failed).collect::<Vec<_>>())?;
    out.set_item(
        "solver_status",
        ticks.clone().map(|t| t.map_or(String::new(), |t| t.status.to_string())).collect::<Vec<_>>(),
    )?;
    out.set_item("solver_iterations", ticks.map(|t| t.map_or(0, |t| t.iterations as u64)).collect::<Vec<_>>())?;
    Ok(())
}

pub fn samples_to_array<'py>(py: Python<'py>, samples: &[Sample]) -> Bound<'py, PyArray2<f64>> {
    rows(py, Sample::FIELDS, samples.iter().flat_map(|s| s.to_array()).collect())
}
