//! Planning on occupancy grids: the grid and its inflation, A*, and the smoothing of a grid
//! path into a collision-free smooth geometric path.

pub mod astar;
pub mod grid;
pub mod smooth;

pub use astar::{astar, astar_on, GridPath, SearchGrid};
pub use grid::{Cell, Occupancy, OccupancyGrid, Thresholds};
pub use smooth::{plan_path, smooth_path};
