//! Collision-free starts for refine (docs/algorithm.md §11.4): a
//! backtracking growth from the base, steered towards the target (or first
//! towards a waypoint, so that the chain goes round the obstacles another
//! way), that ends every prefix with the nearest collision-free tail of the
//! table.

use crate::frame::{Frame, Vector};
use crate::obstacle::Obstacles;
use crate::refine::chain::{Budget, Chain, Earlier};
use crate::refine::moves::{best_tail, Exhausted, Known, Refiner, Scratch};
use crate::refine::tail::TailTable;
use crate::rng::SplitMix64;

/// Tails tried after each grown prefix before the growth steps back.
pub const GROW_TAIL_TRIES: usize = 64;

/// Steps back a steered growth may take per module it grows before it
/// gives up (a growth stuck in a pocket of the obstacles would otherwise
/// try every configuration of the modules in it).
pub const GROW_BACKTRACKS: usize = 8;

/// A point the end of module `module - 1` is steered to before the growth
/// steers towards the target.
#[derive(Debug, Clone, Copy)]
pub struct Waypoint<const D: usize> {
    /// Where the chain should pass.
    pub position: Vector<D>,
    /// The number of modules that lead there.
    pub module: usize,
}

/// How a steered growth orders each module's configurations.
pub struct Steer<'r, const D: usize> {
    /// Each key multiplied by `exp(a·(2u - 1))`, u uniform in [0, 1): the
    /// order perturbed, so that a growth may go another way.
    pub noise: Option<(&'r mut SplitMix64, f64)>,
    /// Steered to a waypoint first.
    pub waypoint: Option<Waypoint<D>>,
}

impl<const D: usize> Steer<'_, D> {
    /// Straight towards the target, unperturbed.
    pub fn straight() -> Self {
        Steer { noise: None, waypoint: None }
    }
}

/// The order in which a growth offers each module's configurations.
pub enum Order<'r, const D: usize> {
    /// By the distance to the goal of the chain completed with the later
    /// modules' mean frames (one evaluation per configuration), nearest
    /// first; the last `t` modules from the table.
    Steered(Steer<'r, D>),
    /// The growth of the real targets (docs/algorithm.md §8): every module
    /// to the last in a random order (one evaluation per configuration), no
    /// table; it finds a free configuration wherever the real targets do.
    Shuffled(&'r mut SplitMix64),
}

/// Grows modules `from..` of `chain` (the modules before `from` kept)
/// depth first: each module reached orders its configurations as `order`
/// says and takes the first whose own area is free; with a steered order a
/// complete prefix takes the nearest collision-free tail among its
/// [`GROW_TAIL_TRIES`] nearest; a dead end steps back one module.
/// Returns whether a collision-free configuration was found (then in `chain`).
pub fn grow<const D: usize, O: Obstacles<D> + ?Sized>(
    chain: &mut Chain<'_, D, O>,
    table: &TailTable<D>,
    from: usize,
    budget: &mut Budget,
    mut order: Order<'_, D>,
) -> Result<bool, Exhausted> {
    let m = chain.m;
    let n = m.n_modules();
    let first = if matches!(order, Order::Shuffled(_)) { n } else { table.first };
    // means[i]: the mean-frame estimate of modules i..N; to_waypoint[i]: of
    // modules i..waypoint.module.
    let mut means = vec![Frame::<D>::identity(); n + 1];
    for i in (0..n).rev() {
        means[i] = m.modules()[i].mean_frame().compose(&means[i + 1]);
    }
    let waypoint = match &order {
        Order::Steered(s) => s.waypoint.filter(|w| w.module > from && w.module <= first),
        Order::Shuffled(_) => None,
    };
    let to_waypoint = waypoint.map(|w| {
        let mut v = vec![Frame::<D>::identity(); w.module + 1];
        for i in (0..w.module).rev() {
            v[i] = m.modules()[i].mean_frame().compose(&v[i + 1]);
        }
        v
    });
    if chain.segment_free(0, from, &Frame::identity(), |k| chain.config[k], Earlier::Chain).is_none() {
        return Ok(false);
    }
    chain.update_from(0);
    let mut scratch = Scratch::default();
    let mut untried: Vec<Vec<usize>> = vec![Vec::new(); first.max(from)];
    let mut i = from;
    let mut reached = true;
    let steered = matches!(order, Order::Steered(_));
    let mut backtracks = 0usize;
    let max_backtracks = GROW_BACKTRACKS * (n - from).max(1);
    loop {
        if i == n {
            chain.update_from(n);
            return Ok(true);
        }
        if i == first {
            let head = chain.bases[first];
            let tries = if first == 0 { usize::MAX } else { GROW_TAIL_TRIES };
            let found = best_tail(chain, table, &mut scratch, budget, &head, f64::INFINITY, tries, Known::Chain)?;
            if let Some((index, _)) = found {
                table.decode(index, &mut chain.config[first..]);
                chain.update_from(first);
                return Ok(true);
            }
            if i == from {
                return Ok(false);
            }
            i -= 1;
            reached = false;
            backtracks += 1;
        }
        let module = &m.modules()[i];
        if reached {
            let count = module.n_configs();
            if !budget.spend(count as u64) {
                return Err(Exhausted);
            }
            let base = chain.bases[i];
            untried[i] = match &mut order {
                Order::Shuffled(rng) => {
                    let mut order: Vec<usize> = (0..count).collect();
                    rng.shuffle(&mut order);
                    order
                }
                Order::Steered(steer) => {
                    let key = |j: usize| match (&waypoint, &to_waypoint) {
                        (Some(w), Some(v)) if i < w.module => {
                            let end = base.compose(module.frame(j)).compose(&v[i + 1]);
                            chain.metric.position_part(&end.b, &w.position)
                        }
                        _ => {
                            chain.metric.distance(&base.compose(module.frame(j)).compose(&means[i + 1]), &chain.target)
                        }
                    };
                    let mut keyed: Vec<(f64, usize)> = Vec::with_capacity(count);
                    for j in 0..count {
                        stop_polled()?;
                        keyed.push((key(j), j));
                    }
                    if let Some((rng, a)) = steer.noise.as_mut() {
                        for k in keyed.iter_mut() {
                            let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                            k.0 *= (*a * (2.0 * u - 1.0)).exp();
                        }
                    }
                    keyed.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
                    keyed.into_iter().map(|(_, j)| j).collect()
                }
            };
            // Tried from the back: the nearest (or the first drawn) last.
        }
        let mut free = None;
        while let Some(j) = untried[i].pop() {
            stop_polled()?;
            if !chain.module_collides(i, j) {
                free = Some(j);
                break;
            }
        }
        match free {
            Some(j) => {
                chain.place(i, j);
                i += 1;
                reached = true;
            }
            None if i == from => return Ok(false),
            None => {
                i -= 1;
                reached = false;
                backtracks += 1;
                if steered && backtracks > max_backtracks {
                    return Ok(false);
                }
            }
        }
    }
}

/// Ends the growth as a spent budget does when a stop was requested (the
/// caller reports it, docs/algorithm.md §15.1). Checked for each
/// configuration a growth orders or tests, not only once per module (the
/// budget's check): the poll comes every [`crate::interrupt::POLL_EVERY`]
/// checks, and with modules of 8000–64000 configurations one check per
/// module answered Ctrl-C seconds late.
#[inline]
fn stop_polled() -> Result<(), Exhausted> {
    crate::interrupt::check().map_err(|_| Exhausted)
}

/// Repairs a colliding `chain` whose modules before `kept` are to be kept if
/// possible: steered growths from `kept`, then from 1, 3, 7, … modules
/// further back (never from the base: that is a start of its own); each
/// within an equal part of what is left of the budget. Whether one found a collision-free configuration
/// (then in `chain`).
pub fn repair<const D: usize, O: Obstacles<D> + ?Sized>(
    chain: &mut Chain<'_, D, O>,
    table: &TailTable<D>,
    kept: usize,
    budget: &mut Budget,
) -> Result<bool, Exhausted> {
    let kept = kept.min(table.first);
    let mut froms = Vec::new();
    let mut back = 0;
    loop {
        let from = kept.saturating_sub(back);
        if from == 0 {
            break;
        }
        froms.push(from);
        back = 2 * back + 1;
    }
    let original = chain.config.clone();
    for (k, &from) in froms.iter().enumerate() {
        let share = (budget.limit - budget.used) / (froms.len() - k) as u64;
        let mut sub = Budget { used: budget.used, limit: budget.used + share };
        chain.config.copy_from_slice(&original);
        let grown = grow(chain, table, from, &mut sub, Order::Steered(Steer::straight()));
        budget.used = sub.used;
        if grown == Ok(true) {
            return Ok(true);
        }
        if budget.used >= budget.limit {
            return Err(Exhausted);
        }
    }
    chain.config.copy_from_slice(&original);
    chain.update_from(0);
    Ok(false)
}

/// A structured kick: the refiner's incumbent regrown from a random prefix
/// module on by the steered growth, its order of configurations perturbed
/// by `rng`, with the nearest free tail: a chain that may go round the
/// obstacles another way from there. False if the growth found nothing free.
pub fn regrow<const D: usize, O: Obstacles<D> + ?Sized>(
    refiner: &mut Refiner<'_, D, O>,
    rng: &mut SplitMix64,
    noise: f64,
) -> Result<bool, Exhausted> {
    let first = refiner.table.first;
    if first == 0 {
        return Ok(false);
    }
    let from = rng.below(first);
    let mut chain = refiner.chain.clone();
    let steer = Steer { noise: Some((rng, noise)), waypoint: None };
    if grow(&mut chain, refiner.table, from, &mut refiner.budget, Order::Steered(steer))? {
        refiner.chain = chain;
        return Ok(true);
    }
    Ok(false)
}
