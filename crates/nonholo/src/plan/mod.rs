//! Planning on occupancy grids: the grid and its inflation, map_server map files, A*, and the
//! smoothing of a grid path into a collision-free smooth geometric path.

pub mod astar;
pub mod grid;
pub mod map_file;
pub mod smooth;

pub use astar::{astar, astar_on, GridPath, SearchGrid};
pub use grid::{Cell, Occupancy, OccupancyGrid, SignedDistance, Thresholds};
pub use map_file::load_map;
pub use smooth::{plan_path, smooth_path};
