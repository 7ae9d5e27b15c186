//! The one error type of the core.
//!
//! Bad input is [`Error::InvalidInput`]: the message names the parameter, its value and what
//! is allowed (`v_max=-1.0 must be > 0 [m/s]`). A well-posed problem without an answer is
//! [`Error::Infeasible`], with the reason. A file that is not what it should be is
//! [`Error::File`], naming the file and the field.

use std::ops::{Bound, RangeBounds};

/// Every fallible call of the core returns this error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter is outside what the call allows.
    #[error("{name}={value} must be {allowed}")]
    InvalidInput {
        /// Parameter name, as the user spells it (`start.v`, `t[3]`).
        name: String,
        /// The offending value, formatted.
        value: String,
        /// What is allowed, with the unit (`> 0 [m/s]`).
        allowed: String,
    },
    /// The input is valid but the problem has no answer (a bound that cannot be met, ...).
    #[error("{0}")]
    Infeasible(String),
    /// A file that cannot be read as what it should be (a map_server YAML and its image):
    /// the message names the file and what is wrong with it.
    #[error("{0}")]
    File(String),
}

/// Result of the core.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::InvalidInput`] for a number.
    pub fn invalid(name: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        Error::InvalidInput { name: name.into(), value: format!("{value:?}"), allowed: allowed.into() }
    }
}

/// `value` must be finite (no NaN, no ±inf).
pub fn finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "finite"))
    }
}

/// The elements of `values` must be finite; the error names `name[i]` (formatted only then:
/// a batch checks every run's values).
pub fn finite_each(name: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => finite(&format!("{name}[{i}]"), values[i]).map(drop),
        None => Ok(()),
    }
}

/// The elements of `values` must be in [0, LARGEST]; the error names `name[i]`.
pub fn non_negative_each(name: &str, values: &[f64], unit: &str) -> Result<()> {
    match values.iter().position(|v| !(v.is_finite() && (0.0..=LARGEST).contains(v))) {
        Some(i) if values[i] > LARGEST && values[i].is_finite() => {
            Err(Error::invalid(format!("{name}[{i}]"), values[i], format!("<= {LARGEST:e} [{unit}]")))
        }
        Some(i) => non_negative(&format!("{name}[{i}]"), values[i], unit).map(drop),
        None => Ok(()),
    }
}

/// `value` must be finite and > 0; `unit` is shown in the message (`m/s`).
pub fn positive(name: &str, value: f64, unit: &str) -> Result<f64> {
    finite_from(name, value, value > 0.0, "> 0", unit)
}

/// `value` must be finite and ≥ 0.
pub fn non_negative(name: &str, value: f64, unit: &str) -> Result<f64> {
    finite_from(name, value, value >= 0.0, ">= 0", unit)
}

/// `value` when it is finite and `in_range`; the message names the bound it misses, or that
/// it must be finite when it is +inf.
fn finite_from(name: &str, value: f64, in_range: bool, bound: &str, unit: &str) -> Result<f64> {
    match value {
        v if v.is_finite() && in_range => Ok(v),
        f64::INFINITY => Err(Error::invalid(name, value, format!("finite [{unit}]"))),
        _ => Err(Error::invalid(name, value, format!("{bound} [{unit}]"))),
    }
}

/// The most steps a run, a table or a gain schedule may hold: 10⁷, and the most periods a
/// batch records over all its runs. A run's record peaks at about 370 bytes a period from
/// Python without a reference (3.7 GB at 10⁷ periods), about 500 with one (its samples and
/// errors); a table of samples about 0.9 GB.
pub const MAX_STEPS: usize = 10_000_000;

/// The number of steps of at most `step` \[s\] that cover `span` \[s\], at least one: `step`
/// must be > 0 and long enough that they are at most [`MAX_STEPS`].
pub fn steps(name: &str, step: f64, span: f64) -> Result<usize> {
    positive(name, step, "s")?;
    let steps = (span / step - 1e-9).ceil().max(1.0);
    if steps <= MAX_STEPS as f64 {
        Ok(steps as usize)
    } else {
        let shortest = span / MAX_STEPS as f64;
        Err(Error::invalid(name, step, format!(">= {shortest:.3e} [s] ({span:?} s in at most {MAX_STEPS} steps)")))
    }
}

/// A count must lie in `allowed`; `what` follows the bound in the message (`(intervals)`).
pub fn count_in(name: &str, value: usize, allowed: impl RangeBounds<usize>, what: &str) -> Result<usize> {
    let bound = match (allowed.start_bound(), allowed.end_bound()) {
        (Bound::Included(&minimum), _) if value < minimum => format!(">= {minimum}"),
        (_, Bound::Included(&maximum)) if value > maximum => format!("<= {maximum}"),
        _ => return Ok(value),
    };
    let allowed = format!("{bound} {what}").trim_end().to_string();
    Err(Error::InvalidInput { name: name.into(), value: value.to_string(), allowed })
}

/// A gain: finite, > 0 and at most [`LARGEST`].
pub fn gain(name: &str, value: f64) -> Result<f64> {
    match value {
        v if v.is_finite() && v > 0.0 && v <= LARGEST => Ok(v),
        v if v.is_finite() && v > LARGEST => Err(Error::invalid(name, value, format!("<= {LARGEST:e}"))),
        _ => Err(Error::invalid(name, value, "finite and > 0")),
    }
}

/// `value` must be > 0 or +inf (a bound that may be switched off); NaN is refused.
pub fn positive_or_inf(name: &str, value: f64, unit: &str) -> Result<f64> {
    if (1.0 / LARGEST..=LARGEST).contains(&value) || value == f64::INFINITY {
        Ok(value)
    } else if value > LARGEST {
        Err(Error::invalid(name, value, format!("<= {LARGEST:e} [{unit}] (inf for no bound)")))
    } else if value > 0.0 {
        Err(Error::invalid(name, value, format!(">= {:e} [{unit}] (inf for no bound)", 1.0 / LARGEST)))
    } else {
        Err(Error::invalid(name, value, format!("> 0 [{unit}] (inf for no bound)")))
    }
}

/// The largest magnitude of a physical setting (a bound, a gain, a speed): products of two
/// stay finite, so that no law overflows to ±inf or NaN from settings that are finite.
pub const LARGEST: f64 = 1e100;

/// `value` must be a coordinate: finite and within ±LARGEST \[m\], so that squared distances
/// stay finite.
pub fn coordinate(name: &str, value: f64) -> Result<f64> {
    finite(name, value)?;
    if value.abs() <= LARGEST {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, format!("within ±{LARGEST:e} [m]")))
    }
}

/// `value` must be within [1/LARGEST, LARGEST]: a length or a rate that divides or multiplies.
pub fn magnitude(name: &str, value: f64, unit: &str) -> Result<f64> {
    positive(name, value, unit)?;
    if (1.0 / LARGEST..=LARGEST).contains(&value) {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, format!("in [{:e}, {LARGEST:e}] [{unit}]", 1.0 / LARGEST)))
    }
}
