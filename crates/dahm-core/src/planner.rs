//! The search for a switching plan (docs/algorithm.md §17.4): a sequence
//! of configurations from a start to a goal, consecutive ones one switch
//! apart (one module to another state), every configuration and every
//! switch collision-free.
//!
//! The switch graph of a 20-module manipulator has 8^20 nodes, so the search
//! is guided: direct orders first (the differing modules switched one at a
//! time, from the tip or from the base), then a bidirectional, lazy,
//! weighted best-first search whose heuristic is the number of modules not
//! yet in the other end's state. Switches are symmetric (the motion from a
//! to b is that from b to a, reversed), so both directions test the same
//! edges; an edge is tested only when the search reaches it, and each test
//! is remembered.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};

use crate::error::{Error, Result};

/// Room for `more` entries in a search's growing structures, or an error:
/// a search given a huge limit grows until memory runs out, and a failed
/// allocation aborts the process (the interpreter with it).
trait Room {
    fn room(&mut self, more: usize) -> std::result::Result<(), std::collections::TryReserveError>;
}

impl<T> Room for Vec<T> {
    fn room(&mut self, more: usize) -> std::result::Result<(), std::collections::TryReserveError> {
        self.try_reserve(more)
    }
}

impl<T: Ord> Room for BinaryHeap<T> {
    fn room(&mut self, more: usize) -> std::result::Result<(), std::collections::TryReserveError> {
        self.try_reserve(more)
    }
}

impl<K: Eq + std::hash::Hash, V> Room for HashMap<K, V> {
    fn room(&mut self, more: usize) -> std::result::Result<(), std::collections::TryReserveError> {
        self.try_reserve(more)
    }
}

impl<K: Eq + std::hash::Hash> Room for HashSet<K> {
    fn room(&mut self, more: usize) -> std::result::Result<(), std::collections::TryReserveError> {
        self.try_reserve(more)
    }
}

/// The error of a search that ran out of memory after `made` tests.
fn out_of_memory(made: u64) -> Error {
    Error::Invalid(format!("the plan's search ran out of memory after {made} tests; give a smaller limit"))
}

/// What the search asks of the scene: whether a configuration is
/// collision-free and whether switching one module is, at every instant.
pub trait Steps {
    /// The first module of `config` from the base that collides, None when
    /// `config` is collision-free. Whether module k collides must depend on
    /// the states of modules 0..=k alone (a module's pose and area do), so
    /// that every configuration with those states collides too.
    fn collision(&mut self, config: &[usize]) -> Result<Option<usize>>;
    /// Whether switching module `i` of `config` to state `j` is collision-free
    /// at every instant (`config` itself being free).
    fn switch_free(&mut self, config: &[usize], i: usize, j: usize) -> Result<bool>;
    /// The number of configurations of module `i`.
    fn states(&self, i: usize) -> usize;
}

/// How a plan was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// The start is the goal.
    Empty,
    /// The differing modules switched one at a time, from the tip.
    TipFirst,
    /// The differing modules switched one at a time, from the base.
    BaseFirst,
    /// The bidirectional best-first search.
    Search,
    /// The best-first search from the start toward a target frame, its goal
    /// the first comparable configuration it reaches (docs/algorithm.md §17.6).
    TowardTarget,
}

impl Strategy {
    /// Every strategy, in the order of their names.
    pub const ALL: [Strategy; 5] =
        [Strategy::Empty, Strategy::TipFirst, Strategy::BaseFirst, Strategy::Search, Strategy::TowardTarget];

    /// The name a plan reports.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Empty => "empty",
            Strategy::TipFirst => "tip-first",
            Strategy::BaseFirst => "base-first",
            Strategy::Search => "search",
            Strategy::TowardTarget => "toward-target",
        }
    }
}

/// How a search ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Found {
    /// A plan: the configurations from the start to the goal.
    Plan(Vec<Vec<usize>>, Strategy),
    /// No plan: `proven` when the search exhausted the configurations
    /// reachable from one end (so none exists), else it stopped at its limit.
    None {
        /// Whether it is proven that no plan exists.
        proven: bool,
    },
}

/// The weight of the heuristic: f = g + W·h. Above 1 the search prefers
/// depth (fewer expansions) to optimality; 2 keeps plans near the shortest
/// on the benchmark's connected pairs while expanding few nodes.
pub const HEURISTIC_WEIGHT: u32 = 2;

/// The search: direct orders, then the bidirectional search, within `limit`
/// tests (configurations and switches). Returns what it found and the tests made.
pub fn search(steps: &mut dyn Steps, start: &[usize], goal: &[usize], limit: u64) -> Result<(Found, u64)> {
    let mut tests = Tests::new(steps, limit);
    if start == goal {
        return Ok((Found::Plan(vec![start.to_vec()], Strategy::Empty), 0));
    }
    for (order, strategy) in [(Order::TipFirst, Strategy::TipFirst), (Order::BaseFirst, Strategy::BaseFirst)] {
        match direct(&mut tests, start, goal, order)? {
            Some(path) => return Ok((Found::Plan(path, strategy), tests.made)),
            None if tests.spent() => return Ok((Found::None { proven: false }, tests.made)),
            None => {}
        }
    }
    let found = bidirectional(&mut tests, start, goal)?;
    Ok((found, tests.made))
}

/// What a search toward a target frame asks besides the scene
/// ([`toward`]): which switches to offer, how promising each is, and where
/// a reached configuration may end.
pub trait Toward {
    /// The switches worth offering from the free `config`, each `(module,
    /// state, estimate)`: the lower the estimate of how close to the target
    /// the switch leads, the sooner it is tested. Offers are not tests: on
    /// long chains of large modules one call may take seconds, so it checks
    /// for a stop (`Err(Interrupted)`) as it goes.
    fn offers(&mut self, config: &[usize]) -> Result<Vec<(usize, usize, Estimate)>>;
    /// Goals that end the search from the reached, free `config` (free and
    /// comparable to the target; `config` itself or a few switches away),
    /// the most promising first; none when there is none. Like the offers,
    /// not tests: it checks for a stop as it goes.
    fn goals(&mut self, config: &[usize]) -> Result<Vec<Vec<usize>>>;
}

/// How close to a target a switch leads: a rank, then a distance (not
/// negative), the lower rank first, the lower distance within a rank.
pub type Estimate = (u32, f64);

/// The most tests a search toward a target spends on joining one reached
/// configuration to one goal it offers (a change of the distal modules).
pub const FINISH_TESTS: u64 = 400;

/// The most goals offered at one reached configuration that the search
/// tries to join, in the order offered.
pub const GOAL_TRIES: usize = 3;

/// The best-first search from `start` toward a target (docs/algorithm.md
/// §17.6): each round tests the most promising switch offered so far from
/// any configuration reached (lazily, as the bidirectional search does), so
/// every configuration reached is reached by tested switches; at each one
/// `toward` may offer goals, of which the first [`GOAL_TRIES`] are tried in
/// turn: a plan of direct orders or a short bidirectional search
/// ([`FINISH_TESTS`]) joins the configuration to it; the plan's
/// detours are then cut ([`shortcut`]). Returns the plan
/// (its last configuration the goal) or no plan within `limit` tests, and
/// the tests made. No plan is `proven` when the search has tested every
/// switch offered from every configuration it reached: that proves only
/// that the offers are exhausted, not that no plan exists.
pub fn toward(steps: &mut dyn Steps, toward: &mut dyn Toward, start: &[usize], limit: u64) -> Result<(Found, u64)> {
    let mut tests = Tests::new(steps, limit);
    let mut nodes: Nodes = vec![(start.to_vec(), None, 0)];
    let mut index: HashMap<Vec<usize>, usize> = HashMap::from([(start.to_vec(), 0)]);
    let mut open: BinaryHeap<Reverse<Offer>> = BinaryHeap::new();
    let (mut n, mut pushed) = (0, 0u64);
    loop {
        crate::interrupt::check()?;
        for goal in toward.goals(&nodes[n].0)?.into_iter().take(GOAL_TRIES) {
            if let Some(tail) = finish(&mut tests, &nodes[n].0, &goal)? {
                let mut path = path_to(&nodes, n);
                path.extend(tail.into_iter().skip(1));
                let path = shortcut(&mut tests, path)?;
                // The start itself good enough: no step, as any empty plan.
                let strategy = if path.len() == 1 { Strategy::Empty } else { Strategy::TowardTarget };
                return Ok((Found::Plan(path, strategy), tests.made));
            }
            if tests.spent() {
                return Ok((Found::None { proven: false }, tests.made));
            }
        }
        for (i, j, (rank, distance)) in toward.offers(&nodes[n].0)? {
            open.room(1).map_err(|_| out_of_memory(tests.made))?;
            open.push(Reverse((rank, distance.max(0.0).to_bits(), pushed, n, i, j)));
            pushed += 1;
        }
        n = loop {
            let Some(Reverse((_, _, _, parent, i, j))) = open.pop() else {
                return Ok((Found::None { proven: true }, tests.made));
            };
            let mut child = nodes[parent].0.clone();
            child[i] = j;
            if index.contains_key(&child) {
                continue;
            }
            match tests.switch(&nodes[parent].0, i, j)? {
                None => return Ok((Found::None { proven: false }, tests.made)),
                Some(false) => continue,
                Some(true) => {}
            }
            index.room(1).and(nodes.room(1)).map_err(|_| out_of_memory(tests.made))?;
            index.insert(child.clone(), nodes.len());
            nodes.push((child, Some(parent), nodes[parent].2 + 1));
            break nodes.len() - 1;
        };
    }
}

/// A tree of configurations: each with its parent's index (None for the
/// root) and its depth.
type Nodes = Vec<(Vec<usize>, Option<usize>, u32)>;

/// A switch offered by the search toward a target: (the estimate's rank,
/// its distance's bits (distances are not negative, so their bits order
/// them), the order offered, the node, the module, the state), least first.
type Offer = (u32, u64, u64, usize, usize, usize);

/// The configurations from the root to node `n` of a tree.
fn path_to(nodes: &Nodes, mut n: usize) -> Vec<Vec<usize>> {
    let mut path = vec![nodes[n].0.clone()];
    while let Some(p) = nodes[n].1 {
        path.push(nodes[p].0.clone());
        n = p;
    }
    path.reverse();
    path
}

/// `path` (consecutive configurations one switch apart) with detours cut
/// (a best-first search wanders): a direct order from its start to its goal
/// when one is free and shorter; else from each configuration kept, the
/// next is the farthest later one that a single free switch reaches (the
/// tests mostly remembered ones; none is made once the limit is reached).
fn shortcut(tests: &mut Tests<'_>, path: Vec<Vec<usize>>) -> Result<Vec<Vec<usize>>> {
    let goal = path.last().expect("a path ends at its goal").clone();
    for order in [Order::TipFirst, Order::BaseFirst] {
        match direct(tests, &path[0], &goal, order)? {
            Some(straight) if straight.len() < path.len() => return Ok(straight),
            _ if tests.spent() => break,
            _ => {}
        }
    }
    let mut out = vec![path[0].clone()];
    let mut k = 0;
    while k + 1 < path.len() {
        let mut next = k + 1;
        for j in (k + 2..path.len()).rev() {
            if hamming(&path[k], &path[j]) != 1 {
                continue;
            }
            let i = (0..path[k].len()).find(|&i| path[k][i] != path[j][i]).expect("one module differs");
            if tests.switch(&path[k], i, path[j][i])? == Some(true) {
                next = j;
                break;
            }
        }
        out.push(path[next].clone());
        k = next;
    }
    Ok(out)
}

/// A plan from `from` to `goal` by direct orders, then the bidirectional
/// search, within [`FINISH_TESTS`] more tests (and the search's limit).
fn finish(tests: &mut Tests<'_>, from: &[usize], goal: &[usize]) -> Result<Option<Vec<Vec<usize>>>> {
    if from == goal {
        return Ok(Some(vec![goal.to_vec()]));
    }
    let limit = tests.limit;
    tests.limit = limit.min(tests.made + FINISH_TESTS);
    let mut found = None;
    for order in [Order::TipFirst, Order::BaseFirst] {
        found = direct(tests, from, goal, order)?;
        if found.is_some() || tests.spent() {
            break;
        }
    }
    if found.is_none() && !tests.spent() {
        if let Found::Plan(path, _) = bidirectional(tests, from, goal)? {
            found = Some(path);
        }
    }
    tests.limit = limit;
    Ok(found)
}

/// The tests of one search, remembered, and their count against the limit.
struct Tests<'a> {
    steps: &'a mut dyn Steps,
    made: u64,
    limit: u64,
    /// Per unordered edge (the smaller configuration first) whether it is free.
    switches: HashMap<(Vec<usize>, usize, usize), bool>,
    configs: HashMap<Vec<usize>, bool>,
    /// The states of modules 0..=k of every configuration tested whose first
    /// colliding module is k: a configuration that begins so collides, no
    /// test needed (docs/algorithm.md §17.4).
    colliding: HashSet<Vec<usize>>,
    /// Whether `colliding` holds a prefix of each length.
    lengths: Vec<bool>,
}

impl<'a> Tests<'a> {
    fn new(steps: &'a mut dyn Steps, limit: u64) -> Self {
        let (switches, configs, colliding) = (HashMap::new(), HashMap::new(), HashSet::new());
        Tests { steps, made: 0, limit, switches, configs, colliding, lengths: Vec::new() }
    }

    fn spent(&self) -> bool {
        self.made >= self.limit
    }

    /// Whether `config` is free (None once the limit is reached): a test,
    /// unless remembered or known to collide by a colliding prefix.
    fn free(&mut self, config: &[usize]) -> Result<Option<bool>> {
        if let Some(&free) = self.configs.get(config) {
            return Ok(Some(free));
        }
        let known = |l: usize| self.lengths.get(l) == Some(&true) && self.colliding.contains(&config[..l]);
        if (1..=config.len()).any(known) {
            return Ok(Some(false));
        }
        if self.spent() {
            return Ok(None);
        }
        self.configs.room(1).and(self.colliding.room(1)).map_err(|_| out_of_memory(self.made))?;
        self.made += 1;
        let collision = self.steps.collision(config)?;
        if let Some(k) = collision {
            self.colliding.insert(config[..=k].to_vec());
            self.lengths.resize(self.lengths.len().max(k + 2), false);
            self.lengths[k + 1] = true;
        }
        self.configs.insert(config.to_vec(), collision.is_none());
        Ok(Some(collision.is_none()))
    }

    /// Whether the switch of module `i` of `from` to state `j` is free, and
    /// `from` with it (None once the limit is reached).
    fn switch(&mut self, from: &[usize], i: usize, j: usize) -> Result<Option<bool>> {
        let mut to = from.to_vec();
        to[i] = j;
        // The same motion either way: key it by the lower end.
        let key = if from < to.as_slice() { (from.to_vec(), i, j) } else { (to.clone(), i, from[i]) };
        if let Some(&free) = self.switches.get(&key) {
            return Ok(Some(free));
        }
        match self.free(&to)? {
            None => return Ok(None),
            Some(false) => {
                self.switches.room(1).map_err(|_| out_of_memory(self.made))?;
                self.switches.insert(key, false);
                return Ok(Some(false));
            }
            Some(true) => {}
        }
        if self.spent() {
            return Ok(None);
        }
        self.switches.room(1).map_err(|_| out_of_memory(self.made))?;
        self.made += 1;
        let free = self.steps.switch_free(from, i, j)?;
        self.switches.insert(key, free);
        Ok(Some(free))
    }
}

#[derive(Clone, Copy)]
enum Order {
    TipFirst,
    BaseFirst,
}

/// The differing modules switched one at a time in `order`, if every
/// switch is free.
fn direct(tests: &mut Tests<'_>, start: &[usize], goal: &[usize], order: Order) -> Result<Option<Vec<Vec<usize>>>> {
    let mut differing: Vec<usize> = (0..start.len()).filter(|&i| start[i] != goal[i]).collect();
    if let Order::TipFirst = order {
        differing.reverse();
    }
    let mut path = vec![start.to_vec()];
    let mut config = start.to_vec();
    for i in differing {
        crate::interrupt::check()?;
        if tests.switch(&config, i, goal[i])? != Some(true) {
            return Ok(None);
        }
        config[i] = goal[i];
        path.push(config.clone());
    }
    Ok(Some(path))
}

/// A candidate edge: the switch of module `i` of node `parent` to state `j`,
/// ordered by `f`, then `h`, then the order it was offered in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Candidate {
    f: u32,
    h: u32,
    order: u64,
    parent: usize,
    i: usize,
    j: usize,
}

/// One end of the bidirectional search.
struct Side {
    /// Configurations reached.
    nodes: Nodes,
    /// Reached configurations by value.
    index: HashMap<Vec<usize>, usize>,
    /// Candidate edges, least first.
    open: BinaryHeap<Reverse<Candidate>>,
    pushed: u64,
}

impl Side {
    fn new(root: &[usize]) -> Self {
        let mut index = HashMap::new();
        index.insert(root.to_vec(), 0);
        Side { nodes: vec![(root.to_vec(), None, 0)], index, open: BinaryHeap::new(), pushed: 0 }
    }

    /// Offers every switch of node `n` (one module to another state).
    fn expand(&mut self, steps: &dyn Steps, n: usize, other_end: &[usize], made: u64) -> Result<()> {
        let offers = (0..self.nodes[n].0.len()).map(|i| steps.states(i) - 1).sum();
        self.open.room(offers).map_err(|_| out_of_memory(made))?;
        let (config, _, g) = &self.nodes[n];
        let h = hamming(config, other_end);
        for i in 0..config.len() {
            for j in 0..steps.states(i) {
                if j == config[i] {
                    continue;
                }
                let h_child = if config[i] == other_end[i] {
                    h + 1
                } else if j == other_end[i] {
                    h - 1
                } else {
                    h
                };
                let f = g + 1 + HEURISTIC_WEIGHT * h_child;
                self.open.push(Reverse(Candidate { f, h: h_child, order: self.pushed, parent: n, i, j }));
                self.pushed += 1;
            }
        }
        Ok(())
    }

    /// The configurations from the root to node `n`.
    fn path_to(&self, n: usize) -> Vec<Vec<usize>> {
        path_to(&self.nodes, n)
    }
}

fn hamming(a: &[usize], b: &[usize]) -> u32 {
    a.iter().zip(b).filter(|(x, y)| x != y).count() as u32
}

/// The bidirectional lazy weighted best-first search: each round pops the
/// best candidate edge of the side with the smaller open list, tests it, and
/// on success adds its configuration to that side; the sides meet when one
/// reaches a configuration the other has.
fn bidirectional(tests: &mut Tests<'_>, start: &[usize], goal: &[usize]) -> Result<Found> {
    let mut sides = [Side::new(start), Side::new(goal)];
    let ends = [goal.to_vec(), start.to_vec()];
    sides[0].expand(tests.steps, 0, &ends[0], 0)?;
    sides[1].expand(tests.steps, 0, &ends[1], 0)?;
    loop {
        crate::interrupt::check()?;
        // An exhausted side proves there is no plan: it reached every configuration it can.
        let s = match (sides[0].open.is_empty(), sides[1].open.is_empty()) {
            (true, _) | (_, true) => return Ok(Found::None { proven: true }),
            _ if sides[0].open.len() <= sides[1].open.len() => 0,
            _ => 1,
        };
        let Reverse(Candidate { parent, i, j, .. }) = sides[s].open.pop().expect("not empty");
        let mut child = sides[s].nodes[parent].0.clone();
        child[i] = j;
        if sides[s].index.contains_key(&child) {
            continue;
        }
        let from = sides[s].nodes[parent].0.clone();
        match tests.switch(&from, i, j)? {
            None => return Ok(Found::None { proven: false }),
            Some(false) => continue,
            Some(true) => {}
        }
        let g = sides[s].nodes[parent].2 + 1;
        let n = sides[s].nodes.len();
        sides[s].nodes.room(1).and(sides[s].index.room(1)).map_err(|_| out_of_memory(tests.made))?;
        sides[s].nodes.push((child.clone(), Some(parent), g));
        sides[s].index.insert(child.clone(), n);
        if let Some(&m) = sides[1 - s].index.get(&child) {
            let (mut forward, mut backward) = if s == 0 {
                (sides[0].path_to(n), sides[1].path_to(m))
            } else {
                (sides[0].path_to(m), sides[1].path_to(n))
            };
            backward.reverse();
            forward.pop();
            forward.extend(backward);
            return Ok(Found::Plan(forward, Strategy::Search));
        }
        sides[s].expand(tests.steps, n, &ends[s], tests.made)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy scene: modules of `k` states; a configuration is free unless
    /// `blocked` names its first colliding module, a switch unless `wall`
    /// says so; the configurations tested are kept.
    struct Toy {
        k: usize,
        blocked: fn(&[usize]) -> Option<usize>,
        wall: fn(&[usize], usize, usize) -> bool,
        tested: Vec<Vec<usize>>,
    }

    impl Steps for Toy {
        fn collision(&mut self, config: &[usize]) -> Result<Option<usize>> {
            self.tested.push(config.to_vec());
            Ok((self.blocked)(config))
        }
        fn switch_free(&mut self, config: &[usize], i: usize, j: usize) -> Result<bool> {
            Ok(!(self.wall)(config, i, j))
        }
        fn states(&self, _: usize) -> usize {
            self.k
        }
    }

    fn check_plan(toy: &mut Toy, plan: &[Vec<usize>], start: &[usize], goal: &[usize]) {
        assert_eq!((plan.first().unwrap().as_slice(), plan.last().unwrap().as_slice()), (start, goal));
        for w in plan.windows(2) {
            let i: Vec<usize> = (0..w[0].len()).filter(|&i| w[0][i] != w[1][i]).collect();
            assert_eq!(i.len(), 1, "{w:?}");
            assert!(toy.collision(&w[1]).unwrap().is_none() && toy.switch_free(&w[0], i[0], w[1][i[0]]).unwrap());
        }
    }

    #[test]
    fn direct_orders_come_first() {
        let mut toy = Toy { k: 3, blocked: |_| None, wall: |_, _, _| false, tested: vec![] };
        let (found, tests) = search(&mut toy, &[0, 0, 0], &[2, 1, 0], 1000).unwrap();
        assert_eq!(found, Found::Plan(vec![vec![0, 0, 0], vec![0, 1, 0], vec![2, 1, 0]], Strategy::TipFirst));
        assert_eq!(tests, 4);
        assert_eq!(Strategy::TipFirst.name(), "tip-first");
        assert_eq!(
            search(&mut toy, &[1, 1], &[1, 1], 10).unwrap(),
            (Found::Plan(vec![vec![1, 1]], Strategy::Empty), 0)
        );
    }

    /// A configuration that begins as one that collided (up to its first
    /// colliding module) is known to collide: no test is made for it, and
    /// the search still finds its plan, or proves there is none.
    #[test]
    fn a_colliding_prefix_is_tested_once() {
        // Module 0 in state 1 collides, whatever the rest; module 1 may
        // change only while module 2 is in state 3.
        let blocked = |c: &[usize]| (c[0] == 1).then_some(0);
        let mut toy = Toy { k: 4, blocked, wall: |c, i, _| i == 1 && c[2] != 3, tested: vec![] };
        let (start, goal) = ([0, 0, 0], [2, 2, 0]);
        let (found, _) = search(&mut toy, &start, &goal, 100_000).unwrap();
        let Found::Plan(plan, _) = found else { panic!("no plan") };
        check_plan(&mut toy, &plan, &start, &goal);
        assert_eq!(toy.tested.iter().filter(|c| c[0] == 1).count(), 1, "{:?}", toy.tested);
        // Module 0 never switches: the other configurations of module 0 in
        // state 1 are offered again and again, never tested; still a proof.
        let mut toy = Toy { k: 4, blocked, wall: |_, i, _| i == 0, tested: vec![] };
        let (found, _) = search(&mut toy, &start, &[2, 2, 3], 100_000).unwrap();
        assert_eq!(found, Found::None { proven: true });
        assert!(toy.tested.iter().filter(|c| c[0] == 1).count() <= 1, "{:?}", toy.tested);
    }

    #[test]
    fn detours_through_other_states() {
        // Module 0 may only change while module 1 is in state 2: no direct order works.
        let mut toy = Toy { k: 3, blocked: |_| None, wall: |c, i, _| i == 0 && c[1] != 2, tested: vec![] };
        let (start, goal) = ([0, 0, 1], [1, 0, 1]);
        let (found, _) = search(&mut toy, &start, &goal, 10_000).unwrap();
        let Found::Plan(plan, strategy) = found else { panic!("no plan") };
        assert_eq!(strategy, Strategy::Search);
        check_plan(&mut toy, &plan, &start, &goal);
        assert_eq!(plan.len(), 4, "{plan:?}");
    }

    /// A toy guide toward the configuration `aim`: every switch offered,
    /// estimated by the modules left to change; a goal where one is left.
    struct Aim(Vec<usize>, usize);

    impl Toward for Aim {
        fn offers(&mut self, config: &[usize]) -> Result<Vec<(usize, usize, Estimate)>> {
            let mut out = Vec::new();
            for i in 0..config.len() {
                for j in (0..self.1).filter(|&j| j != config[i]) {
                    let mut c = config.to_vec();
                    c[i] = j;
                    out.push((i, j, (0, hamming(&c, &self.0) as f64)));
                }
            }
            Ok(out)
        }
        fn goals(&mut self, config: &[usize]) -> Result<Vec<Vec<usize>>> {
            Ok((hamming(config, &self.0) <= 1).then(|| self.0.clone()).into_iter().collect())
        }
    }

    #[test]
    fn the_search_toward_a_target_reaches_its_goal_by_tested_switches() {
        let mut toy = Toy { k: 3, blocked: |_| None, wall: |c, i, _| i == 0 && c[1] != 2, tested: vec![] };
        let (start, aim) = ([0, 0, 1], vec![1, 0, 1]);
        let (found, _) = toward(&mut toy, &mut Aim(aim.clone(), 3), &start, 10_000).unwrap();
        let Found::Plan(plan, strategy) = found else { panic!("no plan") };
        assert_eq!(strategy, Strategy::TowardTarget);
        check_plan(&mut toy, &plan, &start, &aim);
        // Module 0 never switches: the offers run out (proven: of the offers only), or the limit stops it.
        let mut walled = Toy { k: 3, blocked: |_| None, wall: |_, i, _| i == 0, tested: vec![] };
        let (found, _) = toward(&mut walled, &mut Aim(aim.clone(), 3), &start, 10_000).unwrap();
        assert_eq!(found, Found::None { proven: true });
        let (found, tests) = toward(&mut walled, &mut Aim(aim, 3), &start, 5).unwrap();
        assert_eq!((found, tests), (Found::None { proven: false }, 5));
    }

    #[test]
    fn a_separated_goal_is_proven_unreachable_or_stops_at_the_limit() {
        // Module 0 never switches: configurations with another module 0 are out of reach.
        let mut toy = Toy { k: 4, blocked: |_| None, wall: |_, i, _| i == 0, tested: vec![] };
        let (found, _) = search(&mut toy, &[0, 0, 0], &[1, 2, 3], 1_000_000).unwrap();
        assert_eq!(found, Found::None { proven: true });
        let (found, tests) = search(&mut toy, &[0, 0, 0], &[1, 2, 3], 20).unwrap();
        assert_eq!((found, tests), (Found::None { proven: false }, 20));
    }
}
