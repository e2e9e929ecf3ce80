//! Swept tests of a manipulator's steps (docs/algorithm.md §17.3): one or
//! several modules switch at once, over the same s, and the step is free
//! when for every s in [0, 1] no module meets an obstacle and (with
//! `itself`) no two modules at least `self_gap` apart meet. The
//! [`Sweeper`] checks a step, keeps what its switches cost to know, and
//! leaves the test itself to `run`.

use std::sync::Arc;

use crate::error::{invalid, Result};
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::plan::cache::Switches;
use crate::plan::run::{Mover, Run};
use crate::plan::verdict::{Blocked, Sweep};

/// The clearance is looked for up to this many margins (4 cells with the
/// grid's default margin).
pub const CLEARANCE_MARGINS: f64 = 16.0;

/// The default margin with exact shapes (or only the chain itself to
/// avoid), as a fraction of the smallest module's diameter 2R.
pub const EXACT_MARGIN: f64 = 0.1;

/// The default margin with a grid, as a fraction of its cell.
pub const GRID_MARGIN: f64 = 0.25;

/// The least margin a swept test takes, as a fraction of the reach bound:
/// finer ones would subdivide the switch past the precision of its poses.
pub const MIN_MARGIN: f64 = 1e-9;

/// Checks a swept test's margin for a manipulator of reach bound `reach`
/// (at least [`MIN_MARGIN`] of it, finite).
pub fn check_margin(margin: f64, reach: f64) -> Result<()> {
    if !(margin.is_finite() && margin >= MIN_MARGIN * reach) {
        return Err(invalid!("margin must be a finite length of at least {MIN_MARGIN:e} of the reach, got {margin:?}"));
    }
    Ok(())
}

/// Swept tests of one manipulator's steps, sharing between calls each
/// switch's certified profile and the poses sampled (docs/algorithm.md
/// §17.3). Deterministic and safe to share between threads.
pub struct Sweeper<const D: usize> {
    m: Manipulator<D>,
    /// Per module, the index of its distinct module in `switches`.
    kinds: Vec<usize>,
    switches: Vec<Switches<D>>,
    /// The smallest module's diameter 2R (the exact default margin's unit).
    size: f64,
}

impl<const D: usize> Sweeper<D> {
    /// The tests of `m`'s steps.
    pub fn new(m: &Manipulator<D>) -> Self {
        let modules = m.modules();
        let mut kinds = Vec::with_capacity(modules.len());
        let mut firsts: Vec<usize> = Vec::new();
        for (i, module) in modules.iter().enumerate() {
            match firsts.iter().position(|&f| Arc::ptr_eq(&modules[f], module)) {
                Some(k) => kinds.push(k),
                None => {
                    kinds.push(firsts.len());
                    firsts.push(i);
                }
            }
        }
        let size = modules
            .iter()
            .map(|md| 2.0 * md.radii().iter().fold(0.0, |a: f64, &r| a.max(r)))
            .fold(f64::INFINITY, f64::min);
        let switches = firsts.iter().map(|_| Switches::default()).collect();
        Sweeper { m: m.clone(), kinds, switches, size }
    }

    /// The manipulator.
    pub fn manipulator(&self) -> &Manipulator<D> {
        &self.m
    }

    /// The margin δ used unless told otherwise: a quarter of a grid's cell;
    /// with exact shapes, or only the chain itself, a tenth of the smallest
    /// module's diameter.
    pub fn default_margin<O: Obstacles<D> + ?Sized>(&self, avoid: &Avoid<'_, D, O>) -> f64 {
        match avoid.obstacles.and_then(|o| o.resolution()) {
            Some(cell) => GRID_MARGIN * cell,
            None if self.size > 0.0 && self.size.is_finite() => EXACT_MARGIN * self.size,
            None => 1e-3 * self.m.reach(),
        }
    }

    /// Whether the step that switches, at once, module `i` of `config` to
    /// state `j` for each `(i, j)` of `switches` (modules in ascending
    /// order) is free for every s in [0, 1], tested with margin `margin`
    /// (None: [`Sweeper::default_margin`]). The starting configuration is
    /// tested too. Stops on Ctrl-C (`Error::Interrupted`).
    pub fn sweep<O: Obstacles<D> + ?Sized>(
        &self,
        avoid: &Avoid<'_, D, O>,
        config: &[usize],
        switches: &[(usize, usize)],
        margin: Option<f64>,
    ) -> Result<Sweep> {
        crate::interrupt::check()?;
        self.m.check_config(config)?;
        let margin = margin.unwrap_or_else(|| self.default_margin(avoid));
        check_margin(margin, self.m.reach())?;
        self.check_switches(config, switches)?;
        let mut movers = Vec::with_capacity(switches.len());
        for &(i, j) in switches {
            let module = &self.m.modules()[i];
            let switch = self.switches[self.kinds[i]].get(module, config[i], j)?;
            if let Err(e) = &switch.profile {
                let blocked = Blocked::Impossible { module: i, reason: e.to_string() };
                return Ok(Sweep { blocked: Some(blocked), samples: 0, clearance: 0.0, margin });
            }
            movers.push(Mover { module: i, reversed: config[i] > j, switch });
        }
        let cap = CLEARANCE_MARGINS * margin;
        if !avoid.any() {
            return Ok(Sweep { blocked: None, samples: 0, clearance: cap, margin });
        }
        if let Some(c) = avoid.first_contact(&self.m, config)? {
            let blocked = Blocked::Collides { s: 0.0, module: c.module, met: c.met, certain: true };
            return Ok(Sweep { blocked: Some(blocked), samples: 1, clearance: 0.0, margin });
        }
        Run::new(&self.m, avoid, config, switches, movers, margin, cap).sweep()
    }

    fn check_switches(&self, config: &[usize], switches: &[(usize, usize)]) -> Result<()> {
        if switches.is_empty() {
            return Err(invalid!("a step switches at least one module"));
        }
        let n = self.m.n_modules();
        for (k, &(i, j)) in switches.iter().enumerate() {
            if i >= n {
                return Err(invalid!("switches[{k}]: module {i} is out of range ({n} modules)"));
            }
            if k > 0 && i <= switches[k - 1].0 {
                return Err(invalid!("switches must name their modules in ascending order, each once"));
            }
            let states = self.m.modules()[i].n_configs();
            if j >= states {
                return Err(invalid!("switches[{k}]: state {j} of module {i} is out of range ({states} states)"));
            }
            if j == config[i] {
                return Err(invalid!("switches[{k}]: module {i} is already in state {j}"));
            }
        }
        Ok(())
    }
}

/// The swept test of one step with a manipulator's own [`Sweeper`] (which
/// keeps nothing after it: a planner keeps one Sweeper instead).
pub fn sweep<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    config: &[usize],
    switches: &[(usize, usize)],
    margin: Option<f64>,
) -> Result<Sweep> {
    Sweeper::new(m).sweep(avoid, config, switches, margin)
}

#[cfg(test)]
impl<const D: usize> Sweeper<D> {
    /// Each module's growth over the piece `[k, k + 1]·2^-level` of a step,
    /// from the piece's midpoint (for testing the bound of §17.2 directly).
    pub(crate) fn growth_over(
        &self,
        config: &[usize],
        switches: &[(usize, usize)],
        level: u32,
        k: u64,
    ) -> Result<Vec<crate::obstacle::Growth>> {
        self.check_switches(config, switches)?;
        let movers = switches
            .iter()
            .map(|&(i, j)| {
                let switch = self.switches[self.kinds[i]].get(&self.m.modules()[i], config[i], j)?;
                Ok(Mover { module: i, reversed: config[i] > j, switch })
            })
            .collect::<Result<Vec<Mover<D>>>>()?;
        let none: Avoid<'_, D, crate::grid::ObstacleGrid<D>> = Avoid::new(None, false);
        let mut run = Run::new(&self.m, &none, config, switches, movers, 1.0, 1.0);
        let width = 0.5f64.powi(level as i32);
        let (s0, s1) = (k as f64 * width, (k + 1) as f64 * width);
        run.reach_over(0.5 * (s0 + s1), s0, s1);
        run.place(0.5 * (s0 + s1), level)?;
        run.bound();
        Ok(run.growths())
    }
}
