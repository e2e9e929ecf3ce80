//! What a swept test answers (docs/algorithm.md §17.3).

use crate::obstacle::Met;

/// Why a step is not free.
#[derive(Debug, Clone, PartialEq)]
pub enum Blocked {
    /// Module `module` cannot be assembled (or its assembly not certified)
    /// throughout its switch: the step is impossible.
    Impossible {
        /// The module.
        module: usize,
        /// Why.
        reason: String,
    },
    /// Near `s` module `module` may meet `met`: the test at `s`, grown by
    /// the motion bound of its piece, did not clear it. `certain` when it
    /// meets it at `s` itself (with no growth); s = 0 is the starting
    /// configuration.
    Collides {
        /// The instant tested.
        s: f64,
        /// The first module from the base that failed there.
        module: usize,
        /// What it may meet: an obstacle, or an earlier module.
        met: Met,
        /// Whether it meets it at `s` itself.
        certain: bool,
    },
}

/// The answer of a swept test.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// None when the step is free for every s in [0, 1].
    pub blocked: Option<Blocked>,
    /// Instants at which the chain was tested: the starting configuration
    /// and one per piece.
    pub samples: usize,
    /// The least clearance of the moving modules over the step, capped at
    /// [`crate::plan::CLEARANCE_MARGINS`] margins (0 when blocked): no moving module's
    /// body (exact), or area (grid: whole cells k·Δ of free space around the
    /// grown areas), nor any pair whose relative pose changes, comes closer
    /// than this at any s.
    pub clearance: f64,
    /// The margin δ used.
    pub margin: f64,
}

impl Sweep {
    /// Whether the step is free for every s.
    pub fn is_free(&self) -> bool {
        self.blocked.is_none()
    }
}
