//! An independent re-check of a step by dense sampling (docs/algorithm.md
//! §17.5): at evenly spaced instants, each switching module made a
//! one-configuration table module in its pose at that instant, and the chain
//! tested by the ordinary zero-margin tests. It shares nothing with the
//! swept test but the transition itself, so tests and the benchmark use it
//! to confirm the swept test's verdicts; a sample is not a guarantee.

use std::sync::Arc;

use crate::error::{invalid, Result};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{Avoid, Met, Obstacles};

/// The first of `n` (at least 2) evenly spaced instants of the step that
/// switches module `i` of `config` to state `j` for each `(i, j)` of
/// `switches` at which the chain collides: `(s, module, what it meets)`.
pub fn dense_collision<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    config: &[usize],
    switches: &[(usize, usize)],
    n: usize,
) -> Result<Option<(f64, usize, Met)>> {
    m.check_config(config)?;
    if n < 2 {
        return Err(invalid!("a dense check needs at least 2 instants, got {n}"));
    }
    let Some(first) = switches.iter().map(|s| s.0).min() else {
        return Err(invalid!("a step switches at least one module"));
    };
    for k in 0..n {
        crate::interrupt::check()?;
        let s = k as f64 / (n - 1) as f64;
        let mut modules: Vec<Arc<Module<D>>> = m.modules().to_vec();
        let mut c = config.to_vec();
        for &(i, j) in switches {
            if i >= modules.len() {
                return Err(invalid!("module {i} is out of range ({} modules)", modules.len()));
            }
            let (frame, corners) = m.modules()[i].transition(config[i], j, s)?;
            modules[i] = Arc::new(Module::from_table(vec![frame], vec![corners])?);
            c[i] = 0;
        }
        let at_s = Manipulator::new(modules)?.with_self_gap(m.self_gap())?;
        if let Some(o) = avoid.obstacles {
            let frames = at_s.module_frames(&c);
            if let Some(i) = (first..c.len()).find(|&i| o.collides(&frames[i], &at_s.modules()[i], c[i])) {
                return Ok(Some((s, i, Met::Obstacle)));
            }
        }
        if avoid.itself {
            if let Some((k, i)) = at_s.first_self_collision(&c)? {
                return Ok(Some((s, i, Met::Module(k))));
            }
        }
    }
    Ok(None)
}
