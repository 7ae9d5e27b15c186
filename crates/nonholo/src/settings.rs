//! Settings as data. Each field of a settings concept (a tracker's gains, the parking
//! regulator's) carries its name, unit, meaning, default, the values it allows and the range a
//! tuner searches, as Ruckig describes its input parameters. [`Values`] holds a concept's
//! values, each checked against its field; the scenario, sweep and tune readers, the Python
//! classes and `docs/scenarios.md` read the same fields instead of listing them again.

use crate::error::{count_in, gain, non_negative, positive, positive_or_inf, Error, Result};

/// What a field holds and allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A gain: finite, > 0 and at most [`LARGEST`](crate::error::LARGEST).
    Gain,
    /// A finite number > 0 (a period).
    Positive,
    /// A finite number ≥ 0.
    NonNegative,
    /// A number > 0, or infinite for no limit.
    PositiveOrInfinite,
    /// An integer within `min..=max`.
    Count {
        /// The least allowed.
        min: usize,
        /// The most allowed.
        max: usize,
    },
    /// true or false.
    Flag,
    /// `len` gains, one per component.
    Gains {
        /// The number of components.
        len: usize,
    },
}

/// A field's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number.
    Real(f64),
    /// An integer.
    Count(usize),
    /// A switch.
    Flag(bool),
    /// Numbers, one per component.
    Reals(Vec<f64>),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v:?}"),
            Value::Count(n) => write!(f, "{n}"),
            Value::Flag(b) => write!(f, "{b}"),
            Value::Reals(values) => write!(f, "{values:?}"),
        }
    }
}

/// A field's default: a [`Value`] written as a constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Preset {
    /// A number.
    Real(f64),
    /// An integer.
    Count(usize),
    /// A switch.
    Flag(bool),
    /// Numbers, one per component.
    Reals(&'static [f64]),
}

impl Preset {
    /// The value.
    pub fn value(self) -> Value {
        match self {
            Preset::Real(v) => Value::Real(v),
            Preset::Count(n) => Value::Count(n),
            Preset::Flag(b) => Value::Flag(b),
            Preset::Reals(values) => Value::Reals(values.to_vec()),
        }
    }
}

/// The range a tuner searches for a number (a component of one), on a log scale or a linear one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// The smallest value searched.
    pub low: f64,
    /// The largest value searched.
    pub high: f64,
    /// Whether the search is uniform in the logarithm (else in the value).
    pub log: bool,
}

impl Search {
    /// Log-uniform over [low, high].
    pub const fn log(low: f64, high: f64) -> Search {
        Search { low, high, log: true }
    }

    /// Uniform over [low, high].
    pub const fn linear(low: f64, high: f64) -> Search {
        Search { low, high, log: false }
    }
}

/// One setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    /// Its name, as the files and keyword arguments spell it.
    pub name: &'static str,
    /// Its unit (`1/s`, `m`; empty for a pure number).
    pub unit: &'static str,
    /// What it does, in one sentence.
    pub doc: &'static str,
    /// What it holds and allows.
    pub kind: Kind,
    /// Its default.
    pub default: Preset,
    /// The range a tuner searches, one per component; empty where it is not searched.
    pub search: &'static [Search],
    /// Whether a run sets it to its own control period (a scenario, a sweep, the navigator),
    /// so that their files do not hold it.
    pub run_period: bool,
}

impl Field {
    /// A field holding `kind`, at `default`.
    pub const fn new(name: &'static str, unit: &'static str, kind: Kind, default: Preset, doc: &'static str) -> Field {
        Field { name, unit, doc, kind, default, search: &[], run_period: false }
    }

    /// A gain > 0 with its default.
    pub const fn gain(name: &'static str, unit: &'static str, default: f64, doc: &'static str) -> Field {
        Field::new(name, unit, Kind::Gain, Preset::Real(default), doc)
    }

    /// The same number field with another kind (a period, a limit that may be infinite).
    pub const fn of_kind(self, kind: Kind) -> Field {
        Field { kind, ..self }
    }

    /// The same field, searched by a tuner over `search` (one range per component).
    pub const fn searched(self, search: &'static [Search]) -> Field {
        Field { search, ..self }
    }

    /// The same field, set by a run to its control period.
    pub const fn at_run_period(self) -> Field {
        Field { run_period: true, ..self }
    }

    /// `value` if this field allows it; else the error names the field (`q[1]` for a
    /// component) and what it allows.
    pub fn check(&self, value: Value) -> Result<Value> {
        let (name, unit) = (self.name, self.unit);
        let wrong =
            |what: &str| Error::InvalidInput { name: name.into(), value: value.to_string(), allowed: what.into() };
        match (self.kind, &value) {
            (Kind::Gain, &Value::Real(v)) => gain(name, v).map(drop),
            (Kind::Positive, &Value::Real(v)) => positive(name, v, unit).map(drop),
            (Kind::NonNegative, &Value::Real(v)) => non_negative(name, v, unit).map(drop),
            (Kind::PositiveOrInfinite, &Value::Real(v)) => positive_or_inf(name, v, unit).map(drop),
            (Kind::Count { min, max }, &Value::Count(n)) => {
                count_in(name, n, min..=max, &format!("[{unit}]")).map(drop)
            }
            (Kind::Flag, Value::Flag(_)) => Ok(()),
            (Kind::Gains { len }, Value::Reals(values)) if values.len() == len => {
                values.iter().enumerate().try_for_each(|(i, &v)| gain(&format!("{name}[{i}]"), v).map(drop))
            }
            (Kind::Gains { len }, _) => Err(wrong(&format!("a list of {len} numbers > 0"))),
            (Kind::Count { min, .. }, _) => Err(wrong(&format!("an integer >= {min}"))),
            (Kind::Flag, _) => Err(wrong("true or false")),
            _ => Err(wrong("a number")),
        }?;
        Ok(value)
    }
}

/// The values of a concept's fields, each checked against its field, in the fields' order.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    fields: &'static [Field],
    values: Vec<Value>,
}

impl Values {
    /// Every field at its default.
    pub fn defaults(fields: &'static [Field]) -> Values {
        Values { fields, values: fields.iter().map(|f| f.default.value()).collect() }
    }

    /// The defaults with the `given` (name, value) pairs in their place, each checked; a name
    /// that is no field is refused with the names allowed.
    pub fn new(fields: &'static [Field], given: impl IntoIterator<Item = (String, Value)>) -> Result<Values> {
        let mut values = Values::defaults(fields);
        for (name, value) in given {
            values.set(&name, value)?;
        }
        Ok(values)
    }

    /// The field `name`, or an error that lists the names allowed.
    pub fn field(&self, name: &str) -> Result<&'static Field> {
        let fields = self.fields;
        fields.iter().find(|f| f.name == name).ok_or_else(|| {
            let allowed: Vec<&str> = fields.iter().map(|f| f.name).collect();
            Error::InvalidInput {
                name: "setting".into(),
                value: format!("'{name}'"),
                allowed: format!("one of {}", allowed.join(", ")),
            }
        })
    }

    /// Sets the field `name` to `value`, checked.
    pub fn set(&mut self, name: &str, value: Value) -> Result<()> {
        let field = self.field(name)?;
        let i = self.fields.iter().position(|f| std::ptr::eq(f, field)).expect("a field of these settings");
        self.values[i] = field.check(value)?;
        Ok(())
    }

    /// Values given in the fields' order, each checked (a settings struct's own values).
    pub fn in_order(fields: &'static [Field], values: Vec<Value>) -> Result<Values> {
        assert_eq!(fields.len(), values.len(), "one value per field");
        let values = fields.iter().zip(values).map(|(f, v)| f.check(v)).collect::<Result<_>>()?;
        Ok(Values { fields, values })
    }

    /// The fields.
    pub fn fields(&self) -> &'static [Field] {
        self.fields
    }

    /// The (field, value) pairs, in order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static Field, &Value)> {
        self.fields.iter().zip(&self.values)
    }

    fn get(&self, name: &str) -> &Value {
        let i = self.fields.iter().position(|f| f.name == name);
        &self.values[i.unwrap_or_else(|| panic!("{name} is not a field of these settings"))]
    }

    /// The number `name`.
    pub fn real(&self, name: &str) -> f64 {
        match self.get(name) {
            &Value::Real(v) => v,
            other => panic!("{name} holds {other:?}, not a number"),
        }
    }

    /// The integer `name`.
    pub fn count(&self, name: &str) -> usize {
        match self.get(name) {
            &Value::Count(n) => n,
            other => panic!("{name} holds {other:?}, not an integer"),
        }
    }

    /// The switch `name`.
    pub fn flag(&self, name: &str) -> bool {
        match self.get(name) {
            &Value::Flag(b) => b,
            other => panic!("{name} holds {other:?}, not a switch"),
        }
    }

    /// The N numbers `name`.
    pub fn reals<const N: usize>(&self, name: &str) -> [f64; N] {
        match self.get(name) {
            Value::Reals(values) if values.len() == N => std::array::from_fn(|i| values[i]),
            other => panic!("{name} holds {other:?}, not {N} numbers"),
        }
    }
}

/// A settings struct described by its [`Field`]s: built from checked [`Values`], and checked
/// through them.
pub trait Settings: Sized {
    /// Its fields.
    const FIELDS: &'static [Field];
    /// The struct of checked values.
    fn from_values(values: &Values) -> Self;
    /// Its values, in the fields' order.
    fn to_list(&self) -> Vec<Value>;
    /// Its values, each checked against its field.
    fn values(&self) -> Result<Values> {
        Values::in_order(Self::FIELDS, self.to_list())
    }
    /// Every field at its default.
    fn defaults() -> Self {
        Self::from_values(&Values::defaults(Self::FIELDS))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIELDS: &[Field] = &[
        Field::gain("k", "1/s", 2.0, "a gain"),
        Field::new("q", "", Kind::Gains { len: 2 }, Preset::Reals(&[1.0, 3.0]), "weights"),
        Field::new("n", "steps", Kind::Count { min: 1, max: 9 }, Preset::Count(4), "a count"),
    ];

    #[test]
    fn values_default_then_take_the_given_ones_checked() {
        let values = Values::new(FIELDS, [("k".to_string(), Value::Real(5.0))]).unwrap();
        assert_eq!((values.real("k"), values.reals::<2>("q"), values.count("n")), (5.0, [1.0, 3.0], 4));
        let error =
            |name: &str, value: Value| Values::new(FIELDS, [(name.to_string(), value)]).unwrap_err().to_string();
        assert_eq!(error("k", Value::Real(-1.0)), "k=-1.0 must be finite and > 0");
        assert_eq!(error("q", Value::Reals(vec![1.0, f64::NAN])), "q[1]=NaN must be finite and > 0");
        assert_eq!(error("q", Value::Real(1.0)), "q=1.0 must be a list of 2 numbers > 0");
        assert_eq!(error("n", Value::Count(10)), "n=10 must be <= 9 [steps]");
        assert_eq!(error("x", Value::Real(1.0)), "setting='x' must be one of k, q, n");
    }
}
