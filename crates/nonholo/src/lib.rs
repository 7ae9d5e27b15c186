//! # nonholo
//!
//! Motion control for nonholonomic wheeled robots (the unicycle and the differential drive):
//! point-to-point planning by differential flatness, time scaling under bounds, simulation.
//!
//! SI units and radians; frames per REP 103 (x forward, y left, θ counter-clockwise).
//!
//! Sines, cosines and atan2 come from the `libm` crate (inlined, faster than a call into the
//! system's library, and the same bits on every platform, so that a seeded run reproduces
//! exactly on another machine); those of the closed loop's plant and of the laws that run in
//! lanes from [`elementary`], in plain arithmetic that vectorizes (the same bits everywhere
//! too).
//!
//! ```
//! use nonholo::{flat, FlatState, Trajectory, PathTrajectory};
//! let start = FlatState::new(0.0, 0.0, 0.0, 0.0);
//! let goal = FlatState::new(4.0, 2.0, 0.0, 0.0);
//! let plan = flat::plan(start, goal, 10.0, Default::default()).unwrap();
//! let reference = PathTrajectory::from_flat(plan);
//! assert!((reference.sample(10.0).x - 4.0).abs() < 1e-9);
//! ```

pub mod control;
pub mod elementary;
pub mod error;
pub mod flat;
pub mod geometry;
pub mod interval;
pub mod model;
pub mod nav;
pub mod path;
pub mod plan;
pub mod quadrature;
pub mod robot;
pub mod settings;
pub mod sim;
pub mod timing;
pub mod trajectory;
pub mod value;

pub use error::{Error, Result};
pub use flat::{Basis, FlatOptions, FlatState, FlatTrajectory};
pub use geometry::{wrap_angle, Frame, Pose};
pub use model::DiffDrive;
pub use path::{ArcLength, Path, PathPoint, PathRates};
pub use robot::Robot;
pub use timing::{LectureRescaling, PhaseProfile, TimingLaw, UniformLaw};
pub use trajectory::{PathTrajectory, Sample, Trajectory};
