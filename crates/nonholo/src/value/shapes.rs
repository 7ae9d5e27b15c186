//! Targets and obstacles of a value problem as signed distances over the plane, negative inside.

use super::grid::StateGrid;
use crate::error::{coordinate, non_negative, positive, Error, Result};
use crate::plan::OccupancyGrid;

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

/// Where a target or the obstacles are.
#[derive(Debug, Clone, PartialEq)]
pub enum Region {
    /// The union of discs (none: no region).
    Discs(Vec<Disc>),
    /// The blocked cells of an occupancy grid (occupied, unknown, beyond its edge), by their
    /// signed distance ([`OccupancyGrid::signed_distance`], within 0.6 of a cell).
    Map(OccupancyGrid),
}

impl Region {
    /// The signed distance \[m\] to the region at each of the grid's points (C order),
    /// negative inside; `name` in errors.
    pub fn on_grid(&self, name: &str, grid: &StateGrid) -> Result<Vec<f64>> {
        match self {
            Region::Discs(discs) => Ok(sample(grid, union_distance(name, discs)?)),
            Region::Map(map) => {
                let field = map.signed_distance()?;
                Ok(sample(grid, |x, y| field.at(x, y)))
            }
        }
    }
}

/// The obstacles of a value problem: a region grown by `inflation` \[m\] (the robot's radius
/// and a margin, as a costmap's inflation).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacles {
    /// Where they are; no discs: none.
    pub region: Region,
    /// How far they are grown \[m\], ≥ 0.
    pub inflation: f64,
}

impl Obstacles {
    /// The signed distance \[m\] to the grown obstacles at each of the grid's points, negative
    /// inside; None where there are none.
    pub fn on_grid(&self, grid: &StateGrid) -> Result<Option<Vec<f64>>> {
        non_negative("inflation", self.inflation, "m")?;
        if matches!(&self.region, Region::Discs(discs) if discs.is_empty()) {
            return Ok(None);
        }
        let mut distance = self.region.on_grid("obstacles", grid)?;
        distance.iter_mut().for_each(|d| *d -= self.inflation);
        Ok(Some(distance))
    }
}

/// `distance` at each point of a grid over (x, y, …), C order.
fn sample(grid: &StateGrid, distance: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    let mut state = vec![0.0; grid.ndim()];
    (0..grid.len())
        .map(|i| {
            grid.state_at(i, &mut state);
            distance(state[0], state[1])
        })
        .collect()
}
