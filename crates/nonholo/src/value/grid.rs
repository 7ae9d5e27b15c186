//! A Cartesian grid over the state, uniform along each axis, some axes periodic (the heading).

use crate::error::{count_in, finite, Error, Result};

/// The most points a grid may hold (2³⁰: 8 GiB of values in f64).
pub const MAX_POINTS: usize = 1 << 30;

/// A uniform grid over a box of the state space. Along a non-periodic axis the points run from
/// `lo` to `hi` inclusive; along a periodic one (the heading) `hi` is `lo` again and is left
/// out, as in hj_reachability, so that `n` points are `2π / n` apart over [−π, π).
#[derive(Debug, Clone, PartialEq)]
pub struct StateGrid {
    lo: Vec<f64>,
    hi: Vec<f64>,
    shape: Vec<usize>,
    periodic: Vec<bool>,
}

impl StateGrid {
    /// A grid over [lo, hi] with `shape[i]` points along axis i; `periodic` lists the periodic
    /// axes. An axis needs at least 5 points (the WENO5 stencil spans 7 with its ghost cells).
    pub fn new(lo: &[f64], hi: &[f64], shape: &[usize], periodic: &[usize]) -> Result<Self> {
        let n = lo.len();
        if hi.len() != n || shape.len() != n || n == 0 {
            return Err(Error::InvalidInput {
                name: "shape".into(),
                value: format!("{shape:?}"),
                allowed: format!("as many axes as lo ({}) and hi ({}), at least one", n, hi.len()),
            });
        }
        let mut points = 1usize;
        for i in 0..n {
            finite(&format!("lo[{i}]"), lo[i])?;
            finite(&format!("hi[{i}]"), hi[i])?;
            if hi[i] <= lo[i] {
                return Err(Error::invalid(format!("hi[{i}]"), hi[i], format!("> lo[{i}]={:?}", lo[i])));
            }
            count_in(&format!("shape[{i}]"), shape[i], 5..=MAX_POINTS, "points")?;
            points = points.checked_mul(shape[i]).filter(|&p| p <= MAX_POINTS).ok_or_else(|| Error::InvalidInput {
                name: "shape".into(),
                value: format!("{shape:?}"),
                allowed: format!("at most {MAX_POINTS} points in all"),
            })?;
        }
        let mut flags = vec![false; n];
        for &axis in periodic {
            if axis >= n {
                return Err(Error::InvalidInput {
                    name: "periodic".into(),
                    value: format!("{periodic:?}"),
                    allowed: format!("axes in 0..{n}"),
                });
            }
            flags[axis] = true;
        }
        Ok(StateGrid { lo: lo.to_vec(), hi: hi.to_vec(), shape: shape.to_vec(), periodic: flags })
    }

    /// The lower corner of the box.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// The upper corner of the box.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// Points along each axis.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Whether each axis is periodic.
    pub fn periodic(&self) -> &[bool] {
        &self.periodic
    }

    /// The number of axes.
    pub fn ndim(&self) -> usize {
        self.shape.len()
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Never: a grid has at least 5 points along each axis.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The spacing along `axis`.
    pub fn spacing(&self, axis: usize) -> f64 {
        let intervals = if self.periodic[axis] { self.shape[axis] } else { self.shape[axis] - 1 };
        (self.hi[axis] - self.lo[axis]) / intervals as f64
    }

    /// The coordinate of point `index` along `axis`.
    pub fn coordinate(&self, axis: usize, index: usize) -> f64 {
        self.lo[axis] + index as f64 * self.spacing(axis)
    }

    /// The coordinates along `axis`.
    pub fn coordinates(&self, axis: usize) -> Vec<f64> {
        (0..self.shape[axis]).map(|i| self.coordinate(axis, i)).collect()
    }

    /// The stride of `axis` in the values, stored in C order (the last axis contiguous).
    pub fn stride(&self, axis: usize) -> usize {
        self.shape[axis + 1..].iter().product()
    }

    /// The state at flat index `index` (C order), into `out`.
    pub fn state_at(&self, mut index: usize, out: &mut [f64]) {
        for axis in (0..self.ndim()).rev() {
            out[axis] = self.coordinate(axis, index % self.shape[axis]);
            index /= self.shape[axis];
        }
    }

    /// Where `state` falls: along each axis, the lower point's index and the fraction of the
    /// way to the next one (a periodic axis wraps); None outside the box of a non-periodic axis.
    pub fn locate(&self, state: &[f64], cells: &mut [(usize, usize, f64)]) -> Option<()> {
        for axis in 0..self.ndim() {
            let n = self.shape[axis];
            let position = (state[axis] - self.lo[axis]) / self.spacing(axis);
            if !position.is_finite() {
                return None;
            }
            cells[axis] = if self.periodic[axis] {
                let wrapped = position.rem_euclid(n as f64);
                let below = (wrapped.floor() as usize).min(n - 1);
                (below, (below + 1) % n, wrapped - below as f64)
            } else {
                if !(self.lo[axis]..=self.hi[axis]).contains(&state[axis]) {
                    return None;
                }
                // Clamped: at hi, the quotient may exceed n − 1 by a rounding.
                let position = position.clamp(0.0, (n - 1) as f64);
                let below = (position.floor() as usize).min(n - 2);
                (below, below + 1, position - below as f64)
            };
        }
        Some(())
    }

    /// Whether `state` (one number per axis) is finite and in the box of every non-periodic axis.
    pub fn holds(&self, state: &[f64]) -> bool {
        state
            .iter()
            .enumerate()
            .all(|(axis, &x)| x.is_finite() && (self.periodic[axis] || (self.lo[axis]..=self.hi[axis]).contains(&x)))
    }

    /// `state` must lie in the box of every non-periodic axis; the error names it.
    pub fn check_inside(&self, name: &str, state: &[f64]) -> Result<()> {
        if state.len() != self.ndim() {
            return Err(Error::InvalidInput {
                name: name.into(),
                value: format!("{state:?}"),
                allowed: format!("{} numbers (one per axis of the grid)", self.ndim()),
            });
        }
        if self.holds(state) {
            return Ok(());
        }
        Err(Error::InvalidInput {
            name: name.into(),
            value: format!("{state:?}"),
            allowed: format!("inside the grid, from {:?} to {:?}", self.lo, self.hi),
        })
    }
}
