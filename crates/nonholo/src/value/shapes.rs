//! Targets and obstacles of a value problem as signed distances over the plane, negative inside.

use crate::error::{coordinate, positive, Error, Result};

/// A disc in the plane: centre (x, y) \[m\] and radius \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre x \[m\].
    pub x: f64,
    /// Centre y \[m\].
    pub y: f64,
    /// Radius \[m\].
    pub radius: f64,
}

impl Disc {
    /// Checks the centre and the radius; the error names `name`.
    pub fn validate(&self, name: &str) -> Result<()> {
        coordinate(&format!("{name}.x"), self.x)?;
        coordinate(&format!("{name}.y"), self.y)?;
        positive(&format!("{name}.radius"), self.radius, "m")?;
        Ok(())
    }

    /// The signed distance of (x, y) to the disc \[m\]: negative inside.
    pub fn signed_distance(&self, x: f64, y: f64) -> f64 {
        (x - self.x).hypot(y - self.y) - self.radius
    }
}

/// The signed distance to the union of `discs` (the smallest of theirs), named `name` in errors;
/// at least one disc.
pub fn union_distance<'a>(name: &str, discs: &'a [Disc]) -> Result<impl Fn(f64, f64) -> f64 + 'a> {
    if discs.is_empty() {
        return Err(Error::InvalidInput { name: name.into(), value: "[]".into(), allowed: "at least one disc".into() });
    }
    for (i, d) in discs.iter().enumerate() {
        d.validate(&format!("{name}[{i}]"))?;
    }
    Ok(move |x, y| discs.iter().map(|d| d.signed_distance(x, y)).fold(f64::INFINITY, f64::min))
}
