//! Switching (docs/algorithm.md §17): how a module moves while it switches
//! from one configuration to another ([`crate::Module::transition`]), a
//! certified bound on how far it can move ([`crate::Module::motion_bound`],
//! [`Motion`]), and the swept test of a step that switches one or several
//! modules at once: free for every instant, not for samples of it
//! ([`Sweeper`], [`sweep`]).
//!
//! The files depend in one direction: the SE(d) geodesic (`twist`), the
//! interval arithmetic and the profile of speeds, the modules' bounds (VGT,
//! 3-RPS), the transition itself, the cache of switches, the answer, one
//! swept test and the sweeper.

mod cache;
mod check;
mod interval;
mod profile;
mod rps;
mod run;
mod sweep;
mod transition;
mod twist;
mod verdict;
mod vgt;

pub use crate::geometry::Outline;
pub use crate::obstacle::Growth;
pub use check::{dense_collision, instant, Instant};
pub use profile::Motion;
pub use sweep::{check_margin, sweep, Sweeper, CLEARANCE_MARGINS, EXACT_MARGIN, GRID_MARGIN, MIN_MARGIN};
pub use verdict::{Blocked, Sweep};

#[cfg(test)]
mod tests;
