//! dahm-core: obstacle avoidance for discretely actuated hyper-redundant
//! manipulators (DAHMs), after "A new obstacle avoidance method for
//! discretely actuated hyper-redundant manipulators".
//!
//! Everything is generic over the dimension `D` (2 or 3); [`flat`] erases it
//! for callers that learn the dimension at run time (the Python bindings and
//! the fuzz targets), with flat row-major arrays in and out.
//!
//! The files depend in one direction, each only on those before it: frames
//! ([`frame`]), modules, the manipulator, obstacles (the grid and scenes of
//! shapes), the searches (the tie rule, inverse kinematics, escaping), the
//! worker threads (`pool.rs`, shared by refine and batches), the
//! methods (the paper's loop, refine, exhaustive, real targets), one solve,
//! batches, and the flat layer.

#![forbid(unsafe_code)]

mod advice;
mod batch;
pub mod error;
mod exhaustive;
pub mod flat;
pub mod frame;
mod geometry;
pub mod goal;
mod grid;
pub mod interrupt;
mod least;
mod manipulator;
mod module;
mod obstacle;
mod paper;
pub mod plan;
mod planner;
pub mod planning;
mod pool;
mod problem;
mod refine;
mod rng;
pub mod scene;
mod search;
mod self_collision;
mod solve;
mod targets;
pub mod track;
mod workspace;

pub use batch::{solve_batch, Columns, WATCH_EVERY};
pub use error::{Error, Result};
pub use exhaustive::MAX_CONFIGURATIONS;
pub use frame::{polar, rotation_angle, Frame, Metric, MAX_LENGTH};
pub use grid::{ObstacleGrid, Quad, MAX_CELLS};
pub use least::TIE;
pub use manipulator::{Manipulator, MeanMode, DEFAULT_SELF_GAP, MAX_MODULES};
pub use module::{Build, Module};
pub use obstacle::{Avoid, Contact, Met, Obstacles};
pub use planner::Strategy;
pub use problem::{Method, Options, Solution, Status, Step, StepKind};
pub use refine::{DEFAULT_BUDGET, DEFAULT_RESTARTS, RESTART_STRIDE};
pub use rng::SplitMix64;
pub use solve::{answer, solve};
pub use targets::{real_targets, GROWTH_BUDGET};
pub use workspace::{workspace, Workspace, WorkspaceOptions, DEFAULT_SAMPLES, MAX_ENUMERATED, MAX_MAP_CELLS};

/// What the criterion benches measure below the public surface: the
/// pending-pair search and the refine tail table. Not a stable API.
#[doc(hidden)]
pub mod bench {
    pub use crate::refine::TailTable;
    pub use crate::search::Search;
}
