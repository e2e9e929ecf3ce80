//! Real targets [2.4], [4.2]: end frames of random collision-free
//! configurations, grown from the base with backtracking (docs/algorithm.md §8).

use crate::error::{reserve, Error, Result};
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::rng::SplitMix64;

/// The most module-area checks one configuration's growth may make before
/// the obstacles are declared to leave (almost) nothing free: ordinary
/// fields need thousands; a module that always collides would need 8^N.
pub const GROWTH_BUDGET: u64 = 2_000_000;

/// The most configurations, summed over the modules, that a growth holds
/// its untried lists for (512 MiB): every module reached keeps its shuffled
/// configurations until the growth ends, so a chain of 2^16 modules of 2^16
/// configurations each would need 32 GiB.
pub const MAX_GROWTH_CONFIGS: usize = 1 << 26;

/// `count` configurations drawn one after another from one generator, and
/// their end frames.
pub fn real_targets<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    count: usize,
    seed: u64,
) -> Result<Vec<(Frame<D>, Vec<usize>)>> {
    let mut targets = reserve(count, &|| format!("count = {count} real targets"))?;
    each_real_target(m, obstacles, count, seed, |frame, config| targets.push((frame, config)))?;
    Ok(targets)
}

/// [`real_targets`] handed one by one to `take` (end frame, configuration),
/// so that a caller keeps them in buffers it reserved.
pub fn each_real_target<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    count: usize,
    seed: u64,
    mut take: impl FnMut(Frame<D>, Vec<usize>),
) -> Result<()> {
    let total =
        m.modules().iter().try_fold(0usize, |t, x| t.checked_add(x.n_configs()).filter(|&t| t <= MAX_GROWTH_CONFIGS));
    if total.is_none() {
        return Err(Error::Invalid(format!(
            "real_targets: the modules have more than {MAX_GROWTH_CONFIGS} (2^26) configurations in all, more than \
             a growth holds (docs/algorithm.md §15.2)"
        )));
    }
    let mut rng = SplitMix64::new(seed);
    for _ in 0..count {
        crate::interrupt::check()?;
        let config = grow(m, obstacles, &mut rng)?;
        take(m.forward(&config), config);
    }
    Ok(())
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
                // Back at module 0 after trying every deeper choice, the whole
                // chain was searched; on the first visit, module 0 alone failed.
                let why = if reached {
                    "module 0 collides in every configuration".to_string()
                } else {
                    format!("every configuration of the {n} modules was tried")
                };
                return Err(Error::Infeasible(format!(
                    "real_targets: the obstacles leave no collision-free configuration ({why})"
                )));
            }
            None => {
                i -= 1;
                reached = false;
            }
        }
    }
}
