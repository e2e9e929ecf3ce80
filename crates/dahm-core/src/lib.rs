//! dahm-core: obstacle avoidance for discretely actuated hyper-redundant
//! manipulators (DAHMs), after "A new obstacle avoidance method for
//! discretely actuated hyper-redundant manipulators".
//!
//! Everything is generic over the dimension `D` (2 or 3); [`any`] erases it
//! for callers that learn the dimension at run time (the Python bindings).

// `!(a <= b)` is meant: it is also true when a comparison meets a NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod advice;
pub mod any;
pub mod batch;
mod collision;
pub mod error;
mod escaping;
pub mod exhaustive;
pub mod fields;
pub mod frame;
pub mod grid;
pub mod ik;
pub mod interrupt;
pub mod manipulator;
pub mod module;
pub mod obstacle;
pub mod refine;
pub mod rng;
pub mod rps;
pub mod scene;
pub mod solver;
pub mod targets;
pub mod vgt;

pub use batch::{solve_batch, Columns};
pub use error::{Error, Result};
pub use frame::{polar, rotation_angle, Frame, Metric};
pub use grid::ObstacleGrid;
pub use manipulator::{Manipulator, MeanMode};
pub use module::Module;
pub use obstacle::Obstacles;
pub use rng::SplitMix64;
pub use solver::{solve, Method, Options, Solution, Status, Step, StepKind};
pub use targets::real_targets;
