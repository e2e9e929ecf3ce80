//! Switching plans (docs/algorithm.md §17.4) as arrays.

use dahm_core::planning::PlanStatus;
use numpy::PyArrayDyn;
use pyo3::prelude::*;

use crate::{array, to_i64};

/// What the core planned: configurations, steps, their clearances and how
/// the search ended.
#[pyclass(name = "Plan", module = "dahm._core", frozen)]
pub struct Plan(pub dahm_core::planning::Plan);

#[pymethods]
impl Plan {
    /// `(S + 1, N)`: the configurations, start first.
    #[getter]
    fn configs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<i64>> {
        let n = self.0.configs.first().map_or(0, Vec::len);
        array(py, self.0.configs.iter().flat_map(|c| to_i64(c)).collect(), &[self.0.configs.len(), n])
    }
    /// Per step, the `(module, from, to)` of each module that switches.
    #[getter]
    fn steps(&self) -> Vec<Vec<(usize, usize, usize)>> {
        self.0.steps.clone()
    }
    /// Per step, the least clearance of its motion.
    #[getter]
    fn clearances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.0.clearances.clone(), &[self.0.clearances.len()])
    }
    /// "ok" or "no-plan".
    #[getter]
    fn status(&self) -> &'static str {
        self.0.status.name()
    }
    /// With no plan: whether none exists (proven), or the search stopped at its limit.
    #[getter]
    fn proven(&self) -> Option<bool> {
        match self.0.status {
            PlanStatus::Ok => None,
            PlanStatus::NoPlan { proven } => Some(proven),
        }
    }
    /// How the plan was found ("empty", "tip-first", "base-first", "search",
    /// "toward-target"), or None.
    #[getter]
    fn strategy(&self) -> Option<&'static str> {
        self.0.strategy.map(|s| s.name())
    }
    /// The tests made.
    #[getter]
    fn checks(&self) -> u64 {
        self.0.checks
    }
    /// The time the planning took, in seconds.
    #[getter]
    fn online_seconds(&self) -> f64 {
        self.0.online_seconds
    }
    /// The margin δ of the swept tests (the last one tried).
    #[getter]
    fn margin(&self) -> f64 {
        self.0.margin
    }
}
