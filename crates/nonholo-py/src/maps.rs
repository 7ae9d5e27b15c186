//! Occupancy grids and A* on them.

use nonholo::error::{coordinate, magnitude};
use nonholo::plan::Occupancy;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{cell, count, fixed, invalid, pose, rows, to_py};

/// An occupancy grid (row 0 = lowest y): 0 free, 1 occupied, 2 unknown.
#[pyclass(module = "nonholo._core", frozen)]
pub struct OccupancyGrid {
    pub inner: nonholo::plan::OccupancyGrid,
}

#[pymethods]
impl OccupancyGrid {
    /// From cell codes (height, width) u8 (0 free, 1 occupied, 2 unknown), row 0 the lowest.
    #[new]
    #[pyo3(signature = (cells, *, resolution, origin))]
    fn new(cells: &Bound<'_, PyAny>, resolution: f64, origin: Vec<f64>) -> PyResult<Self> {
        let cells = cells.extract::<numpy::PyReadonlyArray2<'_, u8>>().map_err(|_| {
            let given = match (cells.getattr("shape"), cells.getattr("dtype")) {
                (Ok(shape), Ok(dtype)) => format!("an array of shape {shape} and dtype {dtype}"),
                _ => format!("a {}", cells.get_type().name().map_or_else(|_| "value".into(), |n| n.to_string())),
            };
            invalid(format!("cells, {given}, must be a 2-D uint8 array (height, width) of cell codes"))
        })?;
        let array = cells.as_array();
        let (height, width) = (array.nrows(), array.ncols());
        let mut values = Vec::with_capacity(width * height);
        for (i, &c) in array.iter().enumerate() {
            values.push(match c {
                0 => Occupancy::Free,
                1 => Occupancy::Occupied,
                2 => Occupancy::Unknown,
                other => {
                    return Err(invalid(format!(
                        "cells[{}, {}]={other} must be 0 (free), 1 (occupied) or 2 (unknown)",
                        i / width,
                        i % width
                    )))
                }
            });
        }
        let grid = nonholo::plan::OccupancyGrid::new(width, height, resolution, pose(origin, "origin")?, values)
            .map_err(to_py)?;
        Ok(OccupancyGrid { inner: grid })
    }

    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.resolution()
    }

    #[getter]
    fn origin(&self) -> [f64; 3] {
        let o = self.inner.origin();
        [o.x, o.y, o.theta]
    }

    /// Cell codes (height, width): 0 free, 1 occupied, 2 unknown; row 0 the lowest y.
    fn cells<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<u8>> {
        let g = &self.inner;
        let codes: Vec<u8> = g.cells().iter().map(|&c| c as u8).collect();
        Array2::from_shape_vec((g.height(), g.width()), codes).expect("height rows of width").into_pyarray(py)
    }

    /// The grid with cells within `radius` \[m\] of a blocked cell blocked.
    fn inflated(&self, py: Python<'_>, radius: f64) -> PyResult<OccupancyGrid> {
        Ok(OccupancyGrid { inner: py.detach(|| self.inner.inflated(radius)).map_err(to_py)? })
    }

    /// A copy with the disc of `radius` \[m\] about (x, y) \[m\] occupied (an obstacle that appears).
    fn with_disc(&self, x: f64, y: f64, radius: f64) -> PyResult<OccupancyGrid> {
        let mut inner = self.inner.clone();
        let (x, y) = (coordinate("x", x).map_err(to_py)?, coordinate("y", y).map_err(to_py)?);
        inner.add_disc(x, y, magnitude("radius", radius, "m").map_err(to_py)?);
        Ok(OccupancyGrid { inner })
    }

    /// The (column, row) of world point (x, y), or None off the map.
    fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        self.inner.cell_of(x, y)
    }

    /// World position of the centre of cell (column, row).
    fn centre_of(&self, column: &Bound<'_, PyAny>, row: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
        let (column, row) = (count("column", column)?, count("row", row)?);
        if column >= self.inner.width() || row >= self.inner.height() {
            return Err(invalid(format!(
                "cell ({column}, {row}) must be inside the {}x{} grid",
                self.inner.width(),
                self.inner.height()
            )));
        }
        Ok(self.inner.centre_of((column, row)))
    }

    /// A* between world points: (points (n, 2) \[m\], cost \[m\], expansions).
    fn astar<'py>(
        &self,
        py: Python<'py>,
        start: Vec<f64>,
        goal: Vec<f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64, usize)> {
        let (start, goal) = (fixed("start", start, "[x, y]")?, fixed("goal", goal, "[x, y]")?);
        let path = py.detach(|| nonholo::plan::astar(&self.inner, start, goal)).map_err(to_py)?;
        let points: Vec<f64> = path.cells.iter().flat_map(|&c| self.inner.centre_of(c)).collect();
        Ok((rows(py, 2, points), path.cost_cells * self.inner.resolution(), path.expansions))
    }
}

/// A* on a boolean grid (height, width) of free cells, between (column, row) cells: (cells
/// (n, 2) as (column, row), cost in cells, jump points expanded, cells labelled with their move
/// count to the goal), or None when unreachable.
/// The grid of a map_server YAML file and its image (the core's loader).
#[pyfunction]
pub fn load_map(py: Python<'_>, path: std::path::PathBuf) -> PyResult<OccupancyGrid> {
    Ok(OccupancyGrid { inner: py.detach(|| nonholo::plan::load_map(&path)).map_err(to_py)? })
}

#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn astar_cells<'py>(
    py: Python<'py>,
    free: numpy::PyReadonlyArray2<'py, bool>,
    start: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
) -> PyResult<Option<(Bound<'py, numpy::PyArray2<u64>>, f64, usize, usize)>> {
    let (start, goal) = (cell("start", start)?, cell("goal", goal)?);
    let array = free.as_array();
    let (height, width) = (array.nrows(), array.ncols());
    let cells: std::borrow::Cow<[bool]> = match array.as_slice() {
        Some(slice) => slice.into(),
        None => array.iter().copied().collect::<Vec<bool>>().into(),
    };
    let found = py.detach(|| nonholo::plan::astar::astar_cells(&cells, width, height, start, goal)).map_err(to_py)?;
    Ok(found.map(|p| {
        let flat: Vec<u64> = p.cells.iter().flat_map(|&(c, r)| [c as u64, r as u64]).collect();
        let n = p.cells.len();
        let cells = Array2::from_shape_vec((n, 2), flat).expect("n rows of 2").into_pyarray(py);
        (cells, p.cost_cells, p.expansions, p.labelled)
    }))
}

/// A* for many queries (n, 4) of (start column, start row, goal column, goal row) on one
/// boolean grid (height, width), in parallel: (costs in cells (n,), NaN when unreachable;
/// expansions (n,)).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn astar_cells_many<'py>(
    py: Python<'py>,
    free: numpy::PyReadonlyArray2<'py, bool>,
    queries: numpy::PyReadonlyArray2<'py, u64>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<u64>>)> {
    let array = free.as_array();
    let (height, width) = (array.nrows(), array.ncols());
    let queries = queries.as_array();
    if queries.ncols() != 4 {
        return Err(invalid(format!("queries has shape {:?}, expected (n, 4)", queries.shape())));
    }
    let pairs: Vec<_> =
        queries.rows().into_iter().map(|q| ((q[0] as usize, q[1] as usize), (q[2] as usize, q[3] as usize))).collect();
    let cells: Vec<bool> = array.iter().copied().collect();
    let results = py.detach(|| nonholo::plan::astar::astar_many(&cells, width, height, &pairs)).map_err(to_py)?;
    let costs: Vec<f64> = results.iter().map(|r| r.0.unwrap_or(f64::NAN)).collect();
    let expansions: Vec<u64> = results.iter().map(|r| r.1 as u64).collect();
    Ok((costs.into_pyarray(py), expansions.into_pyarray(py)))
}
