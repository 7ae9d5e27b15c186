//! The core's settings as data: each field of a tracker's or the parking regulator's settings,
//! and the Python values read into them.

use nonholo::settings::{self, Kind, Preset, Value, Values};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyString};

use crate::convert::{invalid, shown, to_py};

/// One setting: its name, unit, meaning, default, what it allows and the range a tuner searches.
#[pyclass(module = "nonholo._core", frozen)]
pub struct Field {
    inner: settings::Field,
}

#[pymethods]
impl Field {
    /// Its name, as files and keyword arguments spell it.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.name
    }

    /// Its unit ('' for a pure number).
    #[getter]
    fn unit(&self) -> &'static str {
        self.inner.unit
    }

    /// What it does.
    #[getter]
    fn doc(&self) -> &'static str {
        self.inner.doc
    }

    /// What it holds: 'gain' (> 0), 'positive', 'non_negative', 'positive_or_inf', 'count',
    /// 'flag' or 'gains' (a list of `length` gains).
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind {
            Kind::Gain => "gain",
            Kind::Positive => "positive",
            Kind::NonNegative => "non_negative",
            Kind::PositiveOrInfinite => "positive_or_inf",
            Kind::Count { .. } => "count",
            Kind::Flag => "flag",
            Kind::Gains { .. } => "gains",
        }
    }

    /// The components of a 'gains' field, else None.
    #[getter]
    fn length(&self) -> Option<usize> {
        match self.inner.kind {
            Kind::Gains { len } => Some(len),
            _ => None,
        }
    }

    /// The (least, most) of a 'count' field, else None.
    #[getter]
    fn bounds(&self) -> Option<(usize, usize)> {
        match self.inner.kind {
            Kind::Count { min, max } => Some((min, max)),
            _ => None,
        }
    }

    /// Its default: a float, an int, a bool or a list of floats.
    #[getter]
    fn default<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self.inner.default {
            Preset::Real(v) => v.into_pyobject(py)?.into_any(),
            Preset::Count(n) => n.into_pyobject(py)?.into_any(),
            Preset::Flag(b) => PyBool::new(py, b).to_owned().into_any(),
            Preset::Reals(values) => values.to_vec().into_pyobject(py)?.into_any(),
        })
    }

    /// The ranges a tuner searches, (low, high, log) per component; empty if not searched.
    #[getter]
    fn search(&self) -> Vec<(f64, f64, bool)> {
        self.inner.search.iter().map(|s| (s.low, s.high, s.log)).collect()
    }

    /// Whether a run sets it to its control period (so that files do not hold it).
    #[getter]
    fn run_period(&self) -> bool {
        self.inner.run_period
    }

    fn __repr__(&self) -> String {
        format!("Field({:?}, {}, default={:?})", self.inner.name, self.kind(), self.inner.default)
    }
}

/// The fields as Python objects.
pub fn fields(fields: &'static [settings::Field]) -> Vec<Field> {
    fields.iter().map(|&inner| Field { inner }).collect()
}

/// The refusal of `object` as `name`, naming what is allowed (an InvalidInputError with its
/// field, value and allowed, as the core's).
fn refused(name: String, object: &Bound<'_, PyAny>, allowed: String) -> PyErr {
    to_py(nonholo::Error::InvalidInput { name, value: shown(object), allowed })
}

/// A Python number (not a bool) as a float.
fn number(object: &Bound<'_, PyAny>) -> Option<f64> {
    if object.is_instance_of::<PyBool>() {
        None
    } else {
        object.extract::<f64>().ok()
    }
}

/// The value of `field` from a Python object, or an error naming the field and what it allows;
/// the core checks its range.
fn value_of(field: &settings::Field, object: &Bound<'_, PyAny>) -> PyResult<Value> {
    let name = field.name.to_string();
    Ok(match field.kind {
        Kind::Gain | Kind::Positive | Kind::NonNegative | Kind::PositiveOrInfinite => match number(object) {
            Some(v) => Value::Real(v),
            None if object.is_instance_of::<PyInt>() && !object.is_instance_of::<PyBool>() => {
                return Err(refused(name, object, "a number within the floats' range".into()))
            }
            None => return Err(refused(name, object, "a number".into())),
        },
        Kind::Count { min, .. } => match object.extract::<usize>() {
            Ok(n) if object.is_instance_of::<PyInt>() && !object.is_instance_of::<PyBool>() => Value::Count(n),
            _ => return Err(refused(name, object, format!("an integer >= {min}"))),
        },
        Kind::Flag if object.is_instance_of::<PyBool>() => Value::Flag(object.extract()?),
        Kind::Flag => return Err(refused(name, object, "true or false".into())),
        Kind::Gains { len } => {
            let list = format!("a list of {len} numbers");
            if object.is_instance_of::<PyString>() {
                return Err(refused(name, object, list));
            }
            let items: Vec<Bound<'_, PyAny>> = match object.try_iter().and_then(|items| items.collect()) {
                Ok(items) => items,
                Err(_) => return Err(refused(name, object, list)),
            };
            if items.len() != len {
                return Err(refused(name, object, list));
            }
            let values = items
                .iter()
                .enumerate()
                .map(|(i, item)| number(item).ok_or_else(|| refused(format!("{name}[{i}]"), item, "a number".into())));
            Value::Reals(values.collect::<PyResult<_>>()?)
        }
    })
}

/// The settings of `fields` from a dict of Python values, the defaults for those left out,
/// each checked by the core (an unknown name is refused with the names allowed).
pub fn values_of(fields: &'static [settings::Field], given: Option<&Bound<'_, PyDict>>) -> PyResult<Values> {
    let mut values = Values::defaults(fields);
    for (key, object) in given.into_iter().flat_map(|d| d.iter()) {
        let name: String =
            key.extract().map_err(|_| invalid(format!("a setting's name must be a str, got {}", shown(&key))))?;
        let field = values.field(&name).map_err(to_py)?;
        values.set(&name, value_of(field, &object)?).map_err(to_py)?;
    }
    Ok(values)
}

/// The settings as a dict of Python values.
pub fn to_dict<'py>(py: Python<'py>, values: &Values) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (field, value) in values.iter() {
        match value {
            Value::Real(v) => out.set_item(field.name, v)?,
            Value::Count(n) => out.set_item(field.name, n)?,
            Value::Flag(b) => out.set_item(field.name, b)?,
            Value::Reals(values) => out.set_item(field.name, values.clone())?,
        }
    }
    Ok(out)
}
