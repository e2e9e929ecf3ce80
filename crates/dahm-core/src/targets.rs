//! Real targets [2.4], [4.2]: end frames of random collision-free
//! configurations, grown from the base with backtracking (docs/algorithm.md §8),
//! and, when asked, configurations that also miss themselves (§16).

use crate::error::{reserve, Error, Result};
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::rng::SplitMix64;
use crate::self_collision::{PlacedIndex, Sphere};

/// The most module-area checks one configuration's growth may make before
/// it gives up: ordinary fields need thousands; a module that always
/// collides would need 8^N. A growth that steps back out of a region where
/// every next module collides can spend it too (modules of many
/// configurations scan them all at each step back), so the error says the
/// budget ran out rather than that nothing is free.
pub const GROWTH_BUDGET: u64 = 2_000_000;

/// The module checks, per configuration of the chain's modules (summed),
/// that a growth may make beyond [`GROWTH_BUDGET`], stepping back over
/// stalls whether or not it avoids itself (§8), and at least
/// [`GROWTH_BUDGET`] more: a region it cannot leave one module at a time
/// spent the whole budget of growths over modules of many configurations
/// or over thousands of modules with room to spare (one ball beside 64
/// modules of 64 000: 16 of 100 seeds; 5000 VGT modules avoiding
/// themselves without obstacles: 5 of 8).
pub const EXTENSION_PER_CONFIG: u64 = 16;

/// The module checks per module that a growth avoiding itself on the grid
/// of placed modules ([`PlacedIndex`]) may make beyond [`GROWTH_BUDGET`]
/// (the most of the extensions): its checks cost a third of those that
/// compared every placed module, so its budget runs out in about the time
/// theirs did (5000 VGT modules: 1e7 more checks, 12 s), and a chain of
/// thousands of modules folds into itself again and again (5000 VGT
/// modules, seed 7: 4e6 checks were too few).
const EXTENSION_PER_MODULE: u64 = 2000;

/// The most modules a step back past [`GROWTH_BUDGET`] re-draws: the
/// doubling stops there rather than reach the base and start afresh, as a
/// chain of thousands of modules then folds again before its end.
const MAX_STEP_BACK: usize = 1024;

/// The most configurations, summed over the modules, that a growth holds
/// its untried lists for (512 MiB): every module reached keeps its shuffled
/// configurations until the growth ends, so a chain of 2^16 modules of 2^16
/// configurations each would need 32 GiB.
pub const MAX_GROWTH_CONFIGS: usize = 1 << 26;

/// Module checks per configuration of the modules being re-drawn after
/// which a growth that avoids the chain itself, having reached no module
/// deeper than before, steps back further (§8): a long chain folds into
/// itself, and stepping back one module at a time out of a fold made far
/// below the module that fails would search the fold's whole subtree.
const STALL_CHECKS_PER_CONFIG: u64 = 1;

/// How many modules below the deepest one reached the first step back over
/// a fold re-draws; each further stall doubles it.
const FIRST_STEP_BACK: usize = 8;

/// The fewest modules of a chain whose growth, avoiding itself, keeps its
/// placed modules in a grid ([`PlacedIndex`]): below, comparing every
/// placed sphere costs less than the grid's lookups.
const INDEXED_FROM: usize = 256;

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
/// free (and, with `itself`, that meets no earlier module); a module with
/// none left sends the growth one module back. With `itself`, a growth
/// that reaches no deeper module within [`STALL_CHECKS_PER_CONFIG`] checks
/// per configuration re-drawn steps back over the last [`FIRST_STEP_BACK`]
/// modules below the deepest one reached, twice as many at each further
/// stall, the whole chain at most.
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
    // On long chains, also a grid of them, so that a module's test compares only the spheres near it.
    let mut index = if itself && n >= INDEXED_FROM { PlacedIndex::new(m) } else { None };
    let mut config = vec![0; n];
    let mut i = 0;
    let mut reached = true;
    let mut checks = 0u64;
    // The stall rule's state: the deepest module reached, when, and how far back the next step back goes.
    let (mut deepest, mut deepest_at, mut back) = (0usize, 0u64, FIRST_STEP_BACK);
    let mut stall = stall_checks(m, deepest, back);
    // Past GROWTH_BUDGET the growth goes on with the stall rule whether or not it avoids itself.
    let (mut budget, mut extended) = (GROWTH_BUDGET, false);
    loop {
        if (itself || extended) && checks - deepest_at > stall {
            (i, reached) = (deepest.saturating_sub(back), true);
            (deepest_at, back) = (checks, back.saturating_mul(2));
            if extended {
                back = back.min(MAX_STEP_BACK);
            }
            if i == 0 {
                // Stepped back to the base: a fresh attempt, with its own deepest module.
                (deepest, back) = (0, FIRST_STEP_BACK);
            }
            stall = stall_checks(m, deepest, back);
        }
        let module = &m.modules()[i];
        if reached {
            let mut order: Vec<usize> = (0..module.n_configs()).collect();
            rng.shuffle(&mut order);
            order.reverse(); // popped from the back, so tried in shuffled order
            untried[i] = order;
        }
        if checks > budget && !extended {
            // Where the paper's growth gave up (so that every growth ending within it draws as
            // before): a stall here is a region the growth cannot leave one module at a time, not
            // a lack of room, so it goes on, stepping back over stalls as a growth avoiding itself does.
            (budget, extended) = (extended_budget(m, index.is_some()), true);
            (deepest_at, back) = (checks, FIRST_STEP_BACK);
            stall = stall_checks(m, deepest, back);
        }
        if checks > budget {
            return Err(Error::Infeasible(format!(
                "real_targets: the growth's budget of {budget} module checks ran out before a configuration \
                 {} was found: {}",
                what_is_free(obstacles.is_some(), itself),
                what_leaves(obstacles.is_some(), itself)
            )));
        }
        let (mut placed_sphere, mut stopped) = (None, false);
        if let Some(index) = index.as_mut() {
            index.truncate(i);
        }
        // Polled at every module check: one step of a module of 64000 configurations may scan them all.
        let free = std::iter::from_fn(|| untried[i].pop()).find(|&j| {
            checks += 1;
            if crate::interrupt::check().is_err() {
                stopped = true;
                return true;
            }
            if obstacles.is_some_and(|g| g.collides(&bases[i], module, j)) {
                return false;
            }
            if itself {
                let sphere = m.sphere(i, j, &bases[i]);
                let earlier = |k| (bases[k], config[k]);
                let meets = match &index {
                    Some(index) => m.meets_indexed((i, j, &bases[i], &sphere), index, earlier),
                    None => m.meets_placed(i, j, &bases[i], &sphere, &spheres, earlier),
                };
                if meets {
                    return false;
                }
                placed_sphere = Some(sphere);
            }
            true
        });
        if stopped {
            return Err(Error::Interrupted);
        }
        match free {
            Some(j) => {
                if let Some(sphere) = placed_sphere {
                    spheres[i] = sphere;
                    if let Some(index) = index.as_mut() {
                        index.push(&sphere);
                    }
                }
                config[i] = j;
                bases[i + 1] = bases[i].compose(module.frame(j));
                i += 1;
                if i == n {
                    return Ok(config);
                }
                if i > deepest {
                    (deepest, deepest_at, back) = (i, checks, FIRST_STEP_BACK);
                    stall = stall_checks(m, deepest, back);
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
                // Module 0 meets only obstacles, so only they can leave nothing free here.
                return Err(Error::Infeasible(format!(
                    "real_targets: the obstacles leave no configuration {} ({why})",
                    what_is_free(true, itself)
                )));
            }
            None => {
                i -= 1;
                reached = false;
            }
        }
    }
}

/// The most module checks of a growth once [`GROWTH_BUDGET`] ran out; a
/// growth testing itself on the grid of placed modules has at least
/// [`EXTENSION_PER_MODULE`] more per module.
fn extended_budget<const D: usize>(m: &Manipulator<D>, indexed: bool) -> u64 {
    let configs: u64 = m.modules().iter().map(|x| x.n_configs() as u64).sum();
    let modules = if indexed { EXTENSION_PER_MODULE.saturating_mul(m.n_modules() as u64) } else { 0 };
    GROWTH_BUDGET.saturating_add(EXTENSION_PER_CONFIG.saturating_mul(configs).max(GROWTH_BUDGET).max(modules))
}

/// The checks a stall may make while the `back` modules below the deepest
/// one reached (and it) are re-drawn.
fn stall_checks<const D: usize>(m: &Manipulator<D>, deepest: usize, back: usize) -> u64 {
    let to = deepest.min(m.n_modules() - 1);
    let configs: u64 =
        m.modules()[deepest.saturating_sub(back).min(to)..=to].iter().map(|x| x.n_configs() as u64).sum();
    STALL_CHECKS_PER_CONFIG.saturating_mul(configs)
}

/// What the configuration sought must miss, for the errors.
fn what_is_free(obstacles: bool, itself: bool) -> &'static str {
    match (obstacles, itself) {
        (true, true) => "that misses itself and the obstacles",
        (false, true) => "that misses itself",
        _ => "that is collision-free",
    }
}

/// Why the budget ran out, for the errors.
fn what_leaves(obstacles: bool, itself: bool) -> &'static str {
    match (obstacles, itself) {
        (true, true) => {
            "the obstacles leave little free, or the growth could not step back out of the chain's folds \
                         into itself (long 2D chains fold often, docs/algorithm.md §8)"
        }
        (false, true) => {
            "the growth could not step back out of the chain's folds into itself (long 2D chains fold \
                          often, docs/algorithm.md §8)"
        }
        _ => "the obstacles leave little or nothing free",
    }
}
