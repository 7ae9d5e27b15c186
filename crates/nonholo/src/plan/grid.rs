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

/// A map's signed distance \[m\] at its cells' centres ([`OccupancyGrid::signed_distance`]),
/// read anywhere in the plane by bilinear interpolation.
#[derive(Debug, Clone, PartialEq)]
pub struct SignedDistance {
    /// The map's size, resolution and origin (its cells left out).
    map: OccupancyGrid,
    values: Vec<f64>,
}

impl SignedDistance {
    /// The signed distance at the world point (x, y) \[m\]: bilinear between the cells'
    /// centres; beyond the outer centres, their value less the distance to them (the map's
    /// edge is blocked).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let (w, h) = (self.map.width, self.map.height);
        let (u, v) = self.map.in_cells(x, y);
        let past = |c: f64, n: usize| (0.5 - c).max(c - (n as f64 - 0.5)).max(0.0);
        let beyond = past(u, w).hypot(past(v, h)) * self.map.resolution;
        let (a, b) = ((u - 0.5).clamp(0.0, (w - 1) as f64), (v - 0.5).clamp(0.0, (h - 1) as f64));
        let (c0, r0) = ((a.floor() as usize).min(w.saturating_sub(2)), (b.floor() as usize).min(h.saturating_sub(2)));
        let (c1, r1) = ((c0 + 1).min(w - 1), (r0 + 1).min(h - 1));
        let (fa, fb) = (a - c0 as f64, b - r0 as f64);
        let at = |c: usize, r: usize| self.values[r * w + c];
        let inside =
            (1.0 - fb) * ((1.0 - fa) * at(c0, r0) + fa * at(c1, r0)) + fb * ((1.0 - fa) * at(c0, r1) + fa * at(c1, r1));
        inside - beyond
    }
}

/// An empty buffer for `n` values of a `width` × `height` grid, or an error naming the
/// grid's size when the memory cannot be had (rather than an abort).
fn buffer<T>(n: usize, width: usize, height: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| Error::InvalidInput {
        name: "size".into(),
        value: format!("{width}x{height} cells"),
        allowed: format!(
            "a grid that fits in memory ({} bytes were asked for)",
            n.saturating_mul(std::mem::size_of::<T>())
        ),
    })?;
    Ok(v)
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
        if width.checked_mul(height) != Some(cells.len()) {
            return Err(Error::InvalidInput {
                name: "cells".into(),
                value: format!("{} values", cells.len()),
                allowed: format!("width*height = {width}x{height} values"),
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
        if !(1..=4).contains(&channels) {
            return Err(Error::InvalidInput {
                name: "image".into(),
                value: format!("{channels} channels"),
                allowed: "1 (grey), 2 (grey and alpha), 3 (RGB) or 4 (RGBA) channels".into(),
            });
        }
        if width.checked_mul(height).and_then(|n| n.checked_mul(channels)) != Some(pixels.len()) {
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
        let mut cells = buffer(width * height, width, height)?;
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
        let (u, v) = self.in_cells(x, y);
        if u < 0.0 || v < 0.0 || !u.is_finite() || !v.is_finite() {
            return None;
        }
        let (col, row) = (u.floor() as usize, v.floor() as usize);
        (col < self.width && row < self.height).then_some((col, row))
    }

    /// The world point (x, y) in the grid's frame, in cells: (column, row) coordinates, the
    /// cell (i, j) spanning [i, i + 1) × [j, j + 1).
    fn in_cells(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = libm::sincos(self.origin.theta);
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        ((c * dx + s * dy) / self.resolution, (-s * dx + c * dy) / self.resolution)
    }

    /// The distance \[m\] from the world point (x, y) to the nearest blocked cell's square or
    /// the map's edge, or `reach` \[m\] if none is nearer (0 on a blocked cell, off the map,
    /// and for NaN).
    pub fn clearance(&self, x: f64, y: f64, reach: f64) -> f64 {
        let (u, v) = self.in_cells(x, y);
        let edge = u.min(v).min(self.width as f64 - u).min(self.height as f64 - v);
        // Off the map, on its edge, or NaN.
        if !(u.is_finite() && v.is_finite()) || edge <= 0.0 {
            return 0.0;
        }
        let within = (reach / self.resolution).min(edge).max(0.0);
        self.nearest_square(u, v, within).map_or(within, |(_, d)| d) * self.resolution
    }

    /// The point of a blocked cell's square nearest the world point (x, y) within `reach`
    /// \[m\] (the point itself on a blocked cell), and its distance \[m\]; None if there is none
    /// that near, and for NaN.
    pub fn nearest_blocked(&self, x: f64, y: f64, reach: f64) -> Option<([f64; 2], f64)> {
        let (u, v) = self.in_cells(x, y);
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        let ((qu, qv), d) = self.nearest_square(u, v, (reach / self.resolution).max(0.0))?;
        Some((self.world_of(qu, qv), d * self.resolution))
    }

    /// In cells: the point of a blocked cell's square nearest (u, v) within r, and its distance.
    fn nearest_square(&self, u: f64, v: f64, r: f64) -> Option<((f64, f64), f64)> {
        let span = |centre: f64, cells: usize| {
            let cells = cells as f64;
            (centre - r).floor().clamp(0.0, cells) as usize..(centre + r).ceil().clamp(0.0, cells) as usize
        };
        let mut nearest: Option<((f64, f64), f64)> = None;
        for row in span(v, self.height) {
            for col in span(u, self.width) {
                if !self.is_free((col, row)) {
                    let q = (u.clamp(col as f64, (col + 1) as f64), v.clamp(row as f64, (row + 1) as f64));
                    let d = (u - q.0).abs().hypot((v - q.1).abs());
                    if d <= r && nearest.is_none_or(|(_, best)| d < best) {
                        nearest = Some((q, d));
                    }
                }
            }
        }
        nearest
    }

    /// The world point at (u, v) in cells (the inverse of `in_cells`).
    fn world_of(&self, u: f64, v: f64) -> [f64; 2] {
        let (u, v) = (u * self.resolution, v * self.resolution);
        let (s, c) = libm::sincos(self.origin.theta);
        [self.origin.x + c * u - s * v, self.origin.y + s * u + c * v]
    }

    /// The world position of a cell's centre.
    pub fn centre_of(&self, cell: Cell) -> [f64; 2] {
        self.world_of(cell.0 as f64 + 0.5, cell.1 as f64 + 0.5)
    }

    /// Whether the world point is inside the map and in a free cell.
    pub fn is_free_at(&self, x: f64, y: f64) -> bool {
        self.cell_of(x, y).is_some_and(|cell| self.is_free(cell))
    }

    /// The grid with every cell within `radius` \[m\] of a blocked cell's centre blocked
    /// (occupied and unknown cells grow; cells beyond the map edge count as blocked too).
    pub fn inflated(&self, radius: f64) -> Result<Self> {
        let [grid] = self.inflations([radius])?;
        Ok(grid)
    }

    /// The grid inflated by each of `radii` \[m\] (as [`OccupancyGrid::inflated`]), from one
    /// distance transform.
    pub fn inflations<const N: usize>(&self, radii: [f64; N]) -> Result<[Self; N]> {
        for radius in radii {
            crate::error::non_negative("radius", radius, "m")?;
        }
        let (w, h) = (self.width, self.height);
        // Compared squared, in cells², with the radius: no second buffer of distances.
        let squared = self.squared_clearance()?;
        let mut grids = Vec::with_capacity(N);
        for radius in radii {
            let limit = (radius / self.resolution).powi(2);
            let mut cells = buffer(w * h, w, h)?;
            cells.extend(self.cells.iter().zip(&squared).map(|(&cell, &d2)| {
                if cell == Occupancy::Free && d2 as f64 <= limit {
                    Occupancy::Occupied
                } else {
                    cell
                }
            }));
            grids.push(OccupancyGrid { width: w, height: h, resolution: self.resolution, origin: self.origin, cells });
        }
        Ok(grids.try_into().unwrap_or_else(|_| unreachable!("one grid per radius")))
    }

    /// Each cell's squared distance \[cells²\] from its centre to the nearest blocked cell's
    /// centre, the ring of cells around the map counting as blocked.
    fn squared_clearance(&self) -> Result<Vec<u64>> {
        self.squared_distance_to(|cell| cell != Occupancy::Free, true)
    }

    /// Each cell's squared distance \[cells²\] from its centre to the nearest centre of a cell
    /// where `is_source` holds (and of the ring of cells around the map, if `ring`): the exact
    /// Euclidean distance transform, a pass along the columns and one along the rows over the
    /// lower envelope of parabolas (Felzenszwalb & Huttenlocher 2012), in time linear in the
    /// cells whatever the distances. With no source at all each distance is (w + h + 2)².
    fn squared_distance_to(&self, is_source: impl Fn(Occupancy) -> bool, ring: bool) -> Result<Vec<u64>> {
        let (w, h) = (self.width, self.height);
        let source = |col: usize, row: usize| is_source(self.cells[row * w + col]);
        // Farther than any two cells of the map.
        let far = (w + h + 2) as u64;
        let edge = if ring { 0 } else { far };
        let mut distance = buffer(w * h, w, h)?;
        distance.resize(w * h, 0u64);
        for col in 0..w {
            // Up the column from below it, then down from above.
            let mut d = edge;
            for row in 0..h {
                d = if source(col, row) { 0 } else { (d + 1).min(far) };
                distance[row * w + col] = d;
            }
            d = edge;
            for row in (0..h).rev() {
                d = if source(col, row) { 0 } else { (d + 1).min(far) };
                let k = row * w + col;
                distance[k] = distance[k].min(d).pow(2);
            }
        }
        // Along each row: f(q) is the column distance² at position q (the ring, at 0 and
        // w + 1); the row's distance² at q is min over p of (q − p)² + f(p).
        let n = w + 2;
        let (mut f, mut apex, mut from) = (vec![edge * edge; n], vec![0usize; n], vec![0f64; n + 1]);
        let key = |f: &[u64], p: usize| (f[p] + (p * p) as u64) as f64;
        for row in 0..h {
            f[1..=w].copy_from_slice(&distance[row * w..(row + 1) * w]);
            let mut k = 0;
            (apex[0], from[0], from[1]) = (0, f64::NEG_INFINITY, f64::INFINITY);
            for q in 1..n {
                // Where the parabola from q overtakes the envelope's last one.
                let mut s = (key(&f, q) - key(&f, apex[k])) / (2 * (q - apex[k])) as f64;
                while s <= from[k] {
                    k -= 1;
                    s = (key(&f, q) - key(&f, apex[k])) / (2 * (q - apex[k])) as f64;
                }
                k += 1;
                (apex[k], from[k], from[k + 1]) = (q, s, f64::INFINITY);
            }
            k = 0;
            for q in 1..=w {
                while from[k + 1] < q as f64 {
                    k += 1;
                }
                let p = apex[k];
                distance[row * w + q - 1] = ((q.abs_diff(p) as u64).pow(2) + f[p]).min(far * far);
            }
        }
        Ok(distance)
    }

    /// The signed distance \[m\] to the blocked cells (occupied, unknown, and beyond the map's
    /// edge), negative inside them: at each cell's centre, the exact distance to the nearest
    /// centre of the other kind less half a cell, so that the zero level lies on the cells'
    /// edges (exact along the axes, a fifth of a cell long on the diagonals).
    pub fn signed_distance(&self) -> Result<SignedDistance> {
        let outside = self.squared_distance_to(|cell| cell != Occupancy::Free, true)?;
        let inside = self.squared_distance_to(|cell| cell == Occupancy::Free, false)?;
        let values = self
            .cells
            .iter()
            .zip(outside.iter().zip(&inside))
            .map(|(&cell, (&out, &inn))| {
                let (d2, sign) = if cell == Occupancy::Free { (out, 1.0) } else { (inn, -1.0) };
                sign * ((d2 as f64).sqrt() - 0.5) * self.resolution
            })
            .collect();
        Ok(SignedDistance { map: self.clone_shape(), values })
    }

    /// The grid's size, resolution and origin, without its cells.
    fn clone_shape(&self) -> OccupancyGrid {
        OccupancyGrid {
            width: self.width,
            height: self.height,
            resolution: self.resolution,
            origin: self.origin,
            cells: Vec::new(),
        }
    }

    /// The cells whose centres lie within `radius` \[m\] of the world point (x, y), found in
    /// the disc's bounding box (not over the whole grid).
    fn disc_cells(&self, x: f64, y: f64, radius: f64) -> Vec<Cell> {
        let (u, v) = self.in_cells(x, y);
        let r = radius / self.resolution;
        let span = |centre: f64, cells: usize| {
            let lo = (centre - r - 1.0).floor().clamp(0.0, cells as f64) as usize;
            let hi = (centre + r + 1.0).ceil().clamp(0.0, cells as f64) as usize;
            lo..hi
        };
        let (columns, rows) = (span(u, self.width), span(v, self.height));
        rows.flat_map(|row| columns.clone().map(move |col| (col, row)))
            .filter(|&cell| {
                let [cx, cy] = self.centre_of(cell);
                (cx - x).hypot(cy - y) <= radius
            })
            .collect()
    }

    /// Marks a disc of `radius` \[m\] about (x, y) occupied (an obstacle that appears); the
    /// work is in proportion to the disc's cells.
    pub fn add_disc(&mut self, x: f64, y: f64, radius: f64) {
        for (col, row) in self.disc_cells(x, y, radius) {
            self.cells[row * self.width + col] = Occupancy::Occupied;
        }
    }

    /// Updates this grid, an inflation by `inflation` \[m\] of some map, for a disc of
    /// `radius` \[m\] about (x, y) that appears on that map: the disc's cells occupied and the
    /// free cells within `inflation` of them too; the same grid as inflating the map with the
    /// disc anew, at a cost in proportion to the cells within `inflation` of the disc. Its
    /// distance transform runs on a window around the disc, wide enough that the window's own
    /// edge (which the transform counts as blocked) is farther than `inflation` from every
    /// cell it updates.
    pub fn add_inflated_disc(&mut self, x: f64, y: f64, radius: f64, inflation: f64) -> Result<()> {
        crate::error::non_negative("radius", inflation, "m")?;
        let disc = self.disc_cells(x, y, radius);
        let Some(&(first_col, first_row)) = disc.first() else { return Ok(()) };
        let (mut lo, mut hi) = ((first_col, first_row), (first_col, first_row));
        for &(col, row) in &disc {
            (lo, hi) = ((lo.0.min(col), lo.1.min(row)), (hi.0.max(col), hi.1.max(row)));
        }
        let reach = (inflation / self.resolution).ceil() as usize + 1;
        let pad = 2 * reach + 1;
        // The window: the disc's box grown by `pad` cells each way (it may pass the grid's edge).
        let (w, h) = (hi.0 - lo.0 + 1 + 2 * pad, hi.1 - lo.1 + 1 + 2 * pad);
        let mut cells = buffer(w * h, w, h)?;
        cells.resize(w * h, Occupancy::Free);
        for &(col, row) in &disc {
            cells[(row - lo.1 + pad) * w + (col - lo.0 + pad)] = Occupancy::Occupied;
        }
        let window = OccupancyGrid { width: w, height: h, resolution: self.resolution, origin: self.origin, cells };
        let squared = window.squared_clearance()?;
        let limit = (inflation / self.resolution).powi(2);
        for &(col, row) in &disc {
            self.cells[row * self.width + col] = Occupancy::Occupied;
        }
        // The cells within `reach` of the disc's box, those of the grid.
        let rows = lo.1.saturating_sub(reach)..(hi.1 + reach + 1).min(self.height);
        for row in rows {
            for col in lo.0.saturating_sub(reach)..(hi.0 + reach + 1).min(self.width) {
                let k = row * self.width + col;
                let d2 = squared[(row + pad - lo.1) * w + (col + pad - lo.0)];
                if self.cells[k] == Occupancy::Free && d2 as f64 <= limit {
                    self.cells[k] = Occupancy::Occupied;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{Occupancy, OccupancyGrid};
    use crate::geometry::Pose;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    #[test]
    fn squared_clearance_is_the_distance_to_the_nearest_blocked_cell_or_the_ring() {
        let mut rng = StdRng::seed_from_u64(5);
        for case in 0..300 {
            let (w, h) = (rng.random_range(1..25), rng.random_range(1..25));
            let density = rng.random_range(0.0..0.4);
            let cells: Vec<Occupancy> = (0..w * h)
                .map(|_| if rng.random_bool(density) { Occupancy::Occupied } else { Occupancy::Free })
                .collect();
            let grid = OccupancyGrid::new(w, h, 1.0, Pose::default(), cells).unwrap();
            let clearance = grid.squared_clearance().unwrap();
            for row in 0..h as i64 {
                for col in 0..w as i64 {
                    // Every blocked cell, and every cell of the ring around the map.
                    let blocked =
                        (-1..=h as i64).flat_map(|r| (-1..=w as i64).map(move |c| (c, r))).filter(|&(c, r)| {
                            c < 0
                                || r < 0
                                || c == w as i64
                                || r == h as i64
                                || grid.at((c as usize, r as usize)) != Occupancy::Free
                        });
                    let nearest = blocked.map(|(c, r)| ((c - col).pow(2) + (r - row).pow(2)) as u64).min().unwrap();
                    assert_eq!(clearance[row as usize * w + col as usize], nearest, "case {case}, cell ({col}, {row})");
                }
            }
        }
    }
}

#[cfg(test)]
mod discs {
    use super::{Occupancy, OccupancyGrid};
    use crate::geometry::Pose;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// Adding a disc to an inflated grid gives, cell for cell, the inflation of the map with
    /// the disc; on random clutter, origins with yaw, discs over the edge and off the map.
    #[test]
    fn an_inflated_disc_equals_inflating_anew() {
        let mut rng = StdRng::seed_from_u64(9);
        for case in 0..200 {
            let (w, h) = (rng.random_range(5..60), rng.random_range(5..60));
            let cells: Vec<Occupancy> = (0..w * h)
                .map(|_| match rng.random_range(0..20) {
                    0 => Occupancy::Occupied,
                    1 => Occupancy::Unknown,
                    _ => Occupancy::Free,
                })
                .collect();
            let origin =
                Pose::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(-3.0..3.0));
            let mut map = OccupancyGrid::new(w, h, 0.1, origin, cells).unwrap();
            let inflation = rng.random_range(0.0..0.8);
            let mut inflated = map.inflated(inflation).unwrap();
            for _ in 0..3 {
                let centre = map.centre_of((rng.random_range(0..w), rng.random_range(0..h)));
                let (x, y) = (centre[0] + rng.random_range(-1.0..1.0), centre[1] + rng.random_range(-1.0..1.0));
                let radius = rng.random_range(0.0..1.0);
                map.add_disc(x, y, radius);
                inflated.add_inflated_disc(x, y, radius, inflation).unwrap();
                assert_eq!(inflated, map.inflated(inflation).unwrap(), "case {case}");
            }
        }
    }
}

#[cfg(test)]
mod clearance {
    use super::{Occupancy, OccupancyGrid};
    use crate::geometry::Pose;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// The distance from a point to the nearest blocked square or the map's edge, and that
    /// square's nearest point, against every
    /// blocked cell's four corners taken in the world frame (the distance to a square is to its
    /// nearest point: a corner, or the foot on a side), on random clutter and origins with yaw,
    /// capped at the reach; 0 on a blocked cell and off the map.
    #[test]
    fn clearance_is_the_distance_to_the_nearest_blocked_square_or_the_edge() {
        let mut rng = StdRng::seed_from_u64(21);
        let distance_to_segment = |p: [f64; 2], a: [f64; 2], b: [f64; 2]| {
            let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
            let s = ((ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
            (p[0] - a[0] - s * ab[0]).hypot(p[1] - a[1] - s * ab[1])
        };
        for case in 0..200 {
            let (w, h) = (rng.random_range(2..30), rng.random_range(2..30));
            let cells: Vec<Occupancy> =
                (0..w * h).map(|_| if rng.random_bool(0.1) { Occupancy::Occupied } else { Occupancy::Free }).collect();
            let origin =
                Pose::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(-3.0..3.0));
            let resolution = 0.05;
            let grid = OccupancyGrid::new(w, h, resolution, origin, cells).unwrap();
            // A grid point (u, v) in cells, in the world frame.
            let world = |u: f64, v: f64| {
                let (s, c) = origin.theta.sin_cos();
                let (du, dv) = (u * resolution, v * resolution);
                [origin.x + c * du - s * dv, origin.y + s * du + c * dv]
            };
            for _ in 0..20 {
                let (u, v) = (rng.random_range(-1.0..w as f64 + 1.0), rng.random_range(-1.0..h as f64 + 1.0));
                let p = world(u, v);
                let reach = rng.random_range(0.0..0.5);
                let got = grid.clearance(p[0], p[1], reach);
                let inside = u >= 0.0 && v >= 0.0 && u < w as f64 && v < h as f64;
                let on_blocked = inside && !grid.is_free((u as usize, v as usize));
                if !inside || on_blocked {
                    assert_eq!(got, 0.0, "case {case}: off the map or on a blocked cell");
                    continue;
                }
                let square = |c: f64, r: f64| {
                    let corners = [world(c, r), world(c + 1.0, r), world(c + 1.0, r + 1.0), world(c, r + 1.0)];
                    (0..4)
                        .map(|k| distance_to_segment(p, corners[k], corners[(k + 1) % 4]))
                        .fold(f64::INFINITY, f64::min)
                };
                let edge = [world(0.0, 0.0), world(w as f64, 0.0), world(w as f64, h as f64), world(0.0, h as f64)];
                let to_edge = (0..4).map(|k| distance_to_segment(p, edge[k], edge[(k + 1) % 4])).fold(reach, f64::min);
                let mut to_square = f64::INFINITY;
                for row in 0..h {
                    for col in 0..w {
                        if !grid.is_free((col, row)) {
                            to_square = to_square.min(square(col as f64, row as f64));
                        }
                    }
                }
                let expected = to_edge.min(to_square);
                assert!((got - expected).abs() < 1e-12, "case {case}: {got} against {expected}");
                // The nearest blocked square's point: at that distance, and a hair beyond it (away
                // from p) inside a blocked cell.
                match grid.nearest_blocked(p[0], p[1], reach) {
                    Some((q, d)) => {
                        assert!((d - to_square).abs() < 1e-12 && d <= reach, "case {case}: {d} against {to_square}");
                        assert!(((q[0] - p[0]).hypot(q[1] - p[1]) - d).abs() < 1e-12);
                        let beyond = [q[0] + (q[0] - p[0]) * 1e-6 / d, q[1] + (q[1] - p[1]) * 1e-6 / d];
                        assert!(!grid.is_free_at(beyond[0], beyond[1]), "case {case}");
                    }
                    None => assert!(to_square > reach - 1e-12, "case {case}: a square at {to_square} within {reach}"),
                }
            }
            assert_eq!(grid.clearance(f64::NAN, origin.y, 1.0), 0.0);
            assert_eq!(grid.nearest_blocked(f64::NAN, origin.y, 1.0), None);
            assert_eq!(grid.clearance(origin.x, f64::INFINITY, 1.0), 0.0);
        }
    }
}
