//! Occupancy grids in the ROS map_server convention: row 0 is the lowest y, a cell's world
//! position follows the map origin (x, y, yaw) and the resolution.

use crate::error::{finite, positive, Error, Result};
use crate::geometry::Pose;

/// A cell's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Occupancy {
    /// Free space.
    Free = 0,
    /// An obstacle.
    Occupied = 1,
    /// Not known (map_server's −1); planned as an obstacle.
    Unknown = 2,
}

/// A cell index (column, row); row 0 is the lowest y.
pub type Cell = (usize, usize);

/// map_server's trinary classification of a pixel: p = (255 − v)/255 (v/255 if negated),
/// occupied where p ≥ occupied, free where p ≤ free, unknown between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// occupied_thresh, in [0, 1].
    pub occupied: f64,
    /// free_thresh, in [0, 1], ≤ occupied.
    pub free: f64,
    /// negate: dark pixels are free.
    pub negate: bool,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds { occupied: 0.65, free: 0.196, negate: false }
    }
}

/// An occupancy grid.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution: f64,
    origin: Pose,
    cells: Vec<Occupancy>,
}

impl OccupancyGrid {
    /// A grid of `width` × `height` cells (row-major, row 0 the lowest y), `resolution` \[m\]
    /// per cell, its cell (0, 0) corner at `origin` (x \[m\], y \[m\], yaw \[rad\]).
    pub fn new(width: usize, height: usize, resolution: f64, origin: Pose, cells: Vec<Occupancy>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidInput {
                name: "size".into(),
                value: format!("{width}x{height}"),
                allowed: "at least 1x1 cells".into(),
            });
        }
        if cells.len() != width * height {
            return Err(Error::InvalidInput {
                name: "cells".into(),
                value: format!("{} values", cells.len()),
                allowed: format!("width*height = {} values", width * height),
            });
        }
        positive("resolution", resolution, "m")?;
        finite("origin.x", origin.x)?;
        finite("origin.y", origin.y)?;
        finite("origin.yaw", origin.theta)?;
        Ok(OccupancyGrid { width, height, resolution, origin, cells })
    }

    /// The grid of an image (`height` rows of `width` pixels, `channels` values each, the top
    /// row first, as files store it), classified by `thresholds` (channels averaged).
    pub fn from_image(
        pixels: &[u8],
        width: usize,
        height: usize,
        channels: usize,
        resolution: f64,
        origin: Pose,
        thresholds: Thresholds,
    ) -> Result<Self> {
        if channels == 0 || pixels.len() != width * height * channels {
            return Err(Error::InvalidInput {
                name: "image".into(),
                value: format!("{} bytes", pixels.len()),
                allowed: format!("{width}x{height}x{channels} bytes"),
            });
        }
        for (name, value) in [("occupied_thresh", thresholds.occupied), ("free_thresh", thresholds.free)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(Error::invalid(name, value, "in [0, 1]"));
            }
        }
        if thresholds.free > thresholds.occupied {
            return Err(Error::invalid(
                "free_thresh",
                thresholds.free,
                format!("<= occupied_thresh={:?}", thresholds.occupied),
            ));
        }
        let mut cells = Vec::with_capacity(width * height);
        for row in 0..height {
            let image_row = height - 1 - row;
            for col in 0..width {
                let start = (image_row * width + col) * channels;
                let mean = pixels[start..start + channels].iter().map(|&v| f64::from(v)).sum::<f64>() / channels as f64;
                let p = if thresholds.negate { mean / 255.0 } else { (255.0 - mean) / 255.0 };
                cells.push(if p >= thresholds.occupied {
                    Occupancy::Occupied
                } else if p <= thresholds.free {
                    Occupancy::Free
                } else {
                    Occupancy::Unknown
                });
            }
        }
        OccupancyGrid::new(width, height, resolution, origin, cells)
    }

    /// Width \[cells\].
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height \[cells\].
    pub fn height(&self) -> usize {
        self.height
    }

    /// Resolution [m per cell].
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Origin (x, y, yaw) of the corner of cell (0, 0).
    pub fn origin(&self) -> Pose {
        self.origin
    }

    /// The cells, row-major from the lowest row.
    pub fn cells(&self) -> &[Occupancy] {
        &self.cells
    }

    /// The state of a cell.
    pub fn at(&self, cell: Cell) -> Occupancy {
        self.cells[cell.1 * self.width + cell.0]
    }

    /// Whether a cell is free (unknown counts as blocked).
    pub fn is_free(&self, cell: Cell) -> bool {
        self.at(cell) == Occupancy::Free
    }

    /// The cell holding world point (x, y), if inside the map.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<Cell> {
        let (s, c) = self.origin.theta.sin_cos();
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        let (u, v) = ((c * dx + s * dy) / self.resolution, (-s * dx + c * dy) / self.resolution);
        if u < 0.0 || v < 0.0 || !u.is_finite() || !v.is_finite() {
            return None;
        }
        let (col, row) = (u.floor() as usize, v.floor() as usize);
        (col < self.width && row < self.height).then_some((col, row))
    }

    /// The world position of a cell's centre.
    pub fn centre_of(&self, cell: Cell) -> [f64; 2] {
        let (u, v) = ((cell.0 as f64 + 0.5) * self.resolution, (cell.1 as f64 + 0.5) * self.resolution);
        let (s, c) = self.origin.theta.sin_cos();
        [self.origin.x + c * u - s * v, self.origin.y + s * u + c * v]
    }

    /// Whether the world point is inside the map and in a free cell.
    pub fn is_free_at(&self, x: f64, y: f64) -> bool {
        self.cell_of(x, y).is_some_and(|cell| self.is_free(cell))
    }

    /// The grid with every cell within `radius` \[m\] of a blocked cell's centre blocked
    /// (occupied and unknown cells grow; cells beyond the map edge count as blocked too).
    pub fn inflated(&self, radius: f64) -> Result<Self> {
        crate::error::non_negative("radius", radius, "m")?;
        let reach = (radius / self.resolution).floor() as isize;
        let offsets: Vec<(isize, isize)> = (-reach..=reach)
            .flat_map(|dy| (-reach..=reach).map(move |dx| (dx, dy)))
            .filter(|&(dx, dy)| ((dx * dx + dy * dy) as f64).sqrt() * self.resolution <= radius)
            .collect();
        let mut cells = self.cells.clone();
        let (w, h) = (self.width as isize, self.height as isize);
        for row in 0..h {
            for col in 0..w {
                let blocked = self.cells[(row * w + col) as usize] != Occupancy::Free;
                let near_edge = col < reach || row < reach || col >= w - reach || row >= h - reach;
                if !blocked && !near_edge {
                    continue;
                }
                for &(dx, dy) in &offsets {
                    let (c, r) = (col + dx, row + dy);
                    if blocked {
                        if c >= 0 && r >= 0 && c < w && r < h && cells[(r * w + c) as usize] == Occupancy::Free {
                            cells[(r * w + c) as usize] = Occupancy::Occupied;
                        }
                    } else if c < 0 || r < 0 || c >= w || r >= h {
                        cells[(row * w + col) as usize] = Occupancy::Occupied; // the robot would leave the map
                    }
                }
            }
        }
        OccupancyGrid::new(self.width, self.height, self.resolution, self.origin, cells)
    }

    /// The grid with a disc of `radius` \[m\] about (x, y) marked occupied (an obstacle that
    /// appears).
    pub fn with_disc(&self, x: f64, y: f64, radius: f64) -> Self {
        let mut grid = self.clone();
        for row in 0..self.height {
            for col in 0..self.width {
                let [cx, cy] = self.centre_of((col, row));
                if (cx - x).hypot(cy - y) <= radius {
                    grid.cells[row * self.width + col] = Occupancy::Occupied;
                }
            }
        }
        grid
    }
}
