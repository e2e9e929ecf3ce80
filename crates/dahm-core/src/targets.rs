//! Real targets [2.4], [4.2]: end frames of random collision-free
//! configurations, grown from the base with backtracking (docs/algorithm.md §8),
//! and, when asked, configurations that also miss themselves (§16).

use crate::error::{reserve, Error, Result};
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::rng::SplitMix64;
use crate::self_collision::Sphere;

/// The most module-area checks one configuration's growth may make before
/// it gives up: ordinary fields need thousands; a module that always
/// collides would need 8^N. A growth that steps back out of a region where
/// every next module collides can spend it too (modules of many
/// configurations scan them all at each step back), so the error says the
/// budget ran out rather than that nothing is free.
pub const GROWTH_BUDGET: u64 = 2_000_000;

/// The most configurations, summed over the modules, that a growth holds
/// its untried lists for (512 MiB): every module reached keeps its shuffled
/// configurations until the growth ends, so a chain of 2^16 modules of 2^16
/// configurations each would need 32 GiB.
pub const MAX_GROWTH_CONFIGS: usize = 1 << 26;

/// Module checks per configuration of the chain (summed over its modules)
/// after which a growth that avoids the chain itself starts again from the
/// base, with the draws that follow: a long chain folds into itself, and
/// stepping back one module at a time out of a fold made deep below the
/// last module would search its whole subtree.
const RESTART_CHECKS_PER_CONFIG: u64 = 16;

/// `count` configurations drawn one after another from one generator, and
/// their end frames: the paper's real targets (the chain may meet itself).
pub fn real_targets<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    count: usize,
    seed: u64,
) -> Result<Vec<(Frame<D>, Vec<usize>)>> {
    let mut targets = reserve(count, &|| format!("count = {count} real targets"))?;
    each_real_target(m, obstacles, false, count, seed, |frame, config| targets.push((frame, config)))?;
    Ok(targets)
}

/// [`real_targets`] handed one by one to `take` (end frame, configuration),
/// so that a caller keeps them in buffers it reserved; with `itself`, a
/// module is also refused when it meets a module `self_gap` or more before
/// it, so that no configuration meets itself (the same draws otherwise).
pub fn each_real_target<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    itself: bool,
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
        let config = grow(m, obstacles, itself, &mut rng)?;
        take(m.forward(&config), config);
    }
    Ok(())
}

/// One collision-free configuration: each module reached shuffles its
/// configurations afresh and takes the first untried one whose own area is
/// free (and, with `itself`, that meets no earlier module, the growth
/// starting again from the base after [`RESTART_CHECKS_PER_CONFIG`] checks
/// per configuration); a module with none left sends the growth one module
/// back.
fn grow<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    itself: bool,
    rng: &mut SplitMix64,
) -> Result<Vec<usize>> {
    let n = m.n_modules();
    let mut untried: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut bases = vec![Frame::identity(); n + 1];
    // The placed modules' bounding spheres, so that a far module costs one comparison.
    let mut spheres = vec![Sphere::default(); if itself { n } else { 0 }];
    let mut config = vec![0; n];
    let mut i = 0;
    let mut reached = true;
    let mut checks = 0u64;
    let configs: u64 = m.modules().iter().map(|x| x.n_configs() as u64).sum();
    let per_attempt = if itself { RESTART_CHECKS_PER_CONFIG.saturating_mul(configs) } else { u64::MAX };
    let mut next_poll = 0u64;
    let mut attempt_began = 0u64;
    loop {
        if checks - attempt_began > per_attempt {
            (i, reached, attempt_began) = (0, true, checks);
        }
        let module = &m.modules()[i];
        if reached {
            let mut order: Vec<usize> = (0..module.n_configs()).collect();
            rng.shuffle(&mut order);
            order.reverse(); // popped from the back, so tried in shuffled order
            untried[i] = order;
        }
        if checks > GROWTH_BUDGET {
            let (what, why) = if itself {
                ("that misses itself and the obstacles", "the obstacles and the chain's own folds")
            } else {
                ("that is collision-free", "the obstacles")
            };
            return Err(Error::Infeasible(format!(
                "real_targets: the growth's budget of {GROWTH_BUDGET} module checks ran out before a configuration \
                 {what} was found; {why} leave little or nothing free"
            )));
        }
        // By checks, not steps: one step of a module of 64000 configurations may scan them all.
        if checks >= next_poll {
            crate::interrupt::check()?;
            next_poll = checks + 4096;
        }
        let free = std::iter::from_fn(|| untried[i].pop()).find(|&j| {
            checks += 1;
            let meets_itself = || {
                let sphere = m.sphere(i, j, &bases[i]);
                m.meets_placed(i, j, &bases[i], &sphere, &spheres, |k| (bases[k], config[k]))
            };
            !obstacles.is_some_and(|g| g.collides(&bases[i], module, j)) && (!itself || !meets_itself())
        });
        match free {
            Some(j) => {
                if itself {
                    spheres[i] = m.sphere(i, j, &bases[i]);
                }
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
