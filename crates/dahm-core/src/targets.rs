//! Real targets [2.4], [4.2]: end frames of random collision-free
//! configurations, grown from the base with backtracking (docs/algorithm.md §8).

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::rng::SplitMix64;

/// The most module-area checks one configuration's growth may make before
/// the obstacles are declared to leave (almost) nothing free: ordinary
/// fields need thousands; a module that always collides would need 8^N.
pub const GROWTH_BUDGET: u64 = 2_000_000;

/// `count` configurations drawn one after another from one generator, and
/// their end frames.
pub fn real_targets<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    count: usize,
    seed: u64,
) -> Result<Vec<(Frame<D>, Vec<usize>)>> {
    let mut targets = Vec::new();
    targets
        .try_reserve_exact(count)
        .map_err(|_| Error::Invalid(format!("count = {count} real targets do not fit in memory")))?;
    let mut rng = SplitMix64::new(seed);
    for _ in 0..count {
        crate::interrupt::check()?;
        let config = grow(m, obstacles, &mut rng)?;
        targets.push((m.forward(&config), config));
    }
    Ok(targets)
}

/// One collision-free configuration: each module reached shuffles its
/// configurations afresh and takes the first untried one whose own area is
/// free; a module with none left sends the growth one module back.
fn grow<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    rng: &mut SplitMix64,
) -> Result<Vec<usize>> {
    let n = m.n_modules();
    let mut untried: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut bases = vec![Frame::identity(); n + 1];
    let mut config = vec![0; n];
    let mut i = 0;
    let mut reached = true;
    let (mut checks, mut steps) = (0u64, 0u64);
    loop {
        let module = &m.modules()[i];
        if reached {
            let mut order: Vec<usize> = (0..module.n_configs()).collect();
            rng.shuffle(&mut order);
            order.reverse(); // popped from the back, so tried in shuffled order
            untried[i] = order;
        }
        if checks > GROWTH_BUDGET {
            return Err(Error::Infeasible(format!(
                "real_targets: no collision-free configuration found in {GROWTH_BUDGET} module checks; \
                 the obstacles leave (almost) nothing free"
            )));
        }
        steps += 1;
        if steps % 4096 == 0 {
            crate::interrupt::check()?;
        }
        let free = std::iter::from_fn(|| untried[i].pop()).find(|&j| {
            checks += 1;
            !obstacles.is_some_and(|g| g.collides(&bases[i], module, j))
        });
        match free {
            Some(j) => {
                config[i] = j;
                bases[i + 1] = bases[i].compose(module.frame(j));
                i += 1;
                if i == n {
                    return Ok(config);
                }
                reached = true;
            }
            None if i == 0 => {
                return Err(Error::Infeasible(
                    "real_targets: the obstacles leave no collision-free configuration (module 0 collides in every configuration)".into(),
                ))
            }
            None => {
                i -= 1;
                reached = false;
            }
        }
    }
}
