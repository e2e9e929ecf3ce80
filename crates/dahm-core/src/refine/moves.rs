//! The collision-aware local moves of refine (docs/algorithm.md §11.3): one
//! or two prefix modules re-chosen together with the best collision-free
//! tail from the table, a descent over them that may be left and resumed,
//! and the kicks that leave a local optimum.

use std::cell::{Cell, RefCell};
use std::collections::BinaryHeap;

use crate::frame::Frame;
use crate::least::TIE;
use crate::obstacle::Obstacles;
use crate::refine::chain::{left_divide, Budget, Chain, Earlier};
use crate::refine::kdtree::{Item, Miss};
use crate::refine::tail::TailTable;
use crate::rng::SplitMix64;

/// The budget ran out: the run ends with the best answer so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Exhausted;

/// Reusable buffers of the tail queries.
#[derive(Default)]
pub struct Scratch {
    heap: BinaryHeap<Item>,
    tail: Vec<usize>,
    /// The memo slots of the tail being tested.
    slots: Vec<usize>,
}

/// What the tails tested by one query showed of the first tail modules: the
/// tails a query tests, nearest first, mostly share their first modules,
/// so each of those is tested once per query.
#[derive(Default)]
struct Memo {
    /// Per memo slot of the table ([`TailTable::memo_slots_of`]): `2·query +
    /// free`, what query `query` found of that tail position.
    slots: Vec<Cell<u64>>,
    /// The number of the current query (from 1: a slot of 0 is unknown).
    query: u64,
}

thread_local! {
    /// One memo per thread, not per [`Scratch`]: a search makes many
    /// short-lived scratches, and the memo is too large to clear for each.
    /// The answers do not depend on it (it holds only results of tests).
    static MEMO: RefCell<Memo> = RefCell::default();
}

/// The prefix a tail query completes.
pub enum Prefix<F: FnOnce() -> bool> {
    /// The chain's own, known to be collision-free.
    Chain,
    /// One just tested collision-free by [`Chain::segment_free`] (so staged).
    Staged,
    /// One to test (by `segment_free`, with [`Earlier::Chain`]) once some
    /// tail is below the radius: the closure says whether it is free.
    Check(F),
}

/// A prefix that needs no test (the type of [`Prefix::Chain`] and
/// [`Prefix::Staged`]).
pub type Known = Prefix<fn() -> bool>;

/// The nearest tail after a prefix ending at `head` whose D is below
/// `radius` and that is collision-free there, trying at most `tries` tails.
/// A prefix to check is asked only once some tail is below the radius.
/// Returns the entry and its D.
#[allow(clippy::too_many_arguments)]
pub fn best_tail<const D: usize, O: Obstacles<D> + ?Sized, F: FnOnce() -> bool>(
    chain: &Chain<'_, D, O>,
    table: &TailTable<D>,
    scratch: &mut Scratch,
    budget: &mut Budget,
    head: &Frame<D>,
    radius: f64,
    tries: usize,
    prefix: Prefix<F>,
) -> Result<Option<(usize, f64)>, Exhausted> {
    let query = left_divide(head, &chain.target);
    let first = table.first;
    let tail = &mut scratch.tail;
    tail.resize(chain.config.len() - first, 0);
    // Without self-collision a query seldom tests a second tail, and the
    // memo would cost more than it saves (2% more instructions, measured).
    let memoised = chain.avoid.itself;
    let mut memo = if memoised { MEMO.with(|m| m.take()) } else { Memo::default() };
    memo.query += 1;
    let generation = memo.query;
    if memoised && memo.slots.len() < table.memo_slots() {
        memo.slots.resize(table.memo_slots(), Cell::new(0));
    }
    let memo_slots = &memo.slots;
    let slots = &mut scratch.slots;
    // The first tail tested stages the chain's prefix; the others find it staged.
    let (mut check, mut earlier) = match prefix {
        Prefix::Chain => (None, Earlier::Chain),
        Prefix::Staged => (None, Earlier::Staged),
        Prefix::Check(f) => (Some(f), Earlier::Staged),
    };
    let (mut blocked, mut left) = (false, tries);
    let found = table.tree.first_accepted(
        &table.metric,
        &query,
        radius,
        &mut scratch.heap,
        (&mut budget.used, budget.limit),
        |index, _| {
            if let Some(check) = check.take() {
                if !check() {
                    blocked = true;
                    return true;
                }
            }
            if left == 0 {
                blocked = true;
                return true;
            }
            left -= 1;
            table.decode(index, tail);
            // Within this query, tail module q collides or not by the
            // configurations of tail modules 0..=q alone.
            if memoised {
                table.memo_slots_of(index, slots);
            } else {
                slots.clear();
            }
            let slots = &*slots;
            let known = |k: usize| {
                let v = memo_slots[*slots.get(k - first)?].get();
                (v >> 1 == generation).then_some(v & 1 == 1)
            };
            let learn = |k: usize, free: bool| {
                if let Some(&s) = slots.get(k - first) {
                    memo_slots[s].set(generation << 1 | u64::from(free));
                }
            };
            let free = chain
                .segment_free_with(first, chain.config.len(), head, |k| tail[k - first], earlier, known, learn)
                .is_some();
            earlier = Earlier::Staged;
            free
        },
    );
    if memoised {
        MEMO.with(|m| m.replace(memo));
    }
    match found {
        Ok(_) if blocked => Ok(None),
        Ok(hit) => Ok(Some(hit)),
        Err(Miss::None) => Ok(None),
        Err(Miss::Budget) => Err(Exhausted),
    }
}

/// Where a resumable descent stands: the next single and pair moves, how
/// many of each in a row have failed, and whether the single moves are at
/// rest.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cursor {
    /// The next pair to try.
    pub next: usize,
    /// Pair moves in a row that did not improve.
    pub quiet: usize,
    /// Whether no single move improves the incumbent.
    pub singles_done: bool,
    /// Whether a pair improved the incumbent since the single moves last ran.
    pub changed: bool,
    /// The next single move ([`Refiner::single_move`]).
    pub single: usize,
    /// Single moves in a row that did not improve.
    pub single_quiet: usize,
}

impl Cursor {
    /// A descent from an incumbent whose single moves are at rest, or not.
    pub fn new(singles_done: bool) -> Self {
        Cursor { singles_done, ..Cursor::default() }
    }

    /// Records that pair `p` of `n` was tried (and whether it improved) and
    /// moves on to the next; when the circle closes after a change, the
    /// single moves are to run again.
    fn pair_tried(&mut self, p: usize, n: usize, improved: bool) {
        if improved {
            self.quiet = 0;
            self.changed = true;
        } else {
            self.quiet += 1;
        }
        self.next = (p + 1) % n;
        if self.next == 0 && self.changed {
            self.changed = false;
            self.singles_done = false;
            self.single_quiet = 0;
        }
    }

    /// Whether the descent is at a local optimum of both neighbourhoods
    /// (`pairs` pair moves in a row failed, single moves at rest).
    pub fn settled(&self, pairs: usize) -> bool {
        self.singles_done && !self.changed && self.quiet >= pairs
    }
}

/// A descent's state: the incumbent, the table and the budget.
pub struct Refiner<'a, const D: usize, O: Obstacles<D> + ?Sized> {
    /// The incumbent, the tail table, the budget and the caller's tolerance.
    pub chain: Chain<'a, D, O>,
    pub table: &'a TailTable<D>,
    pub budget: Budget,
    pub tol: Option<(f64, f64)>,
    scratch: Scratch,
}

impl<'a, const D: usize, O: Obstacles<D> + ?Sized> Refiner<'a, D, O> {
    /// A descent from `chain`.
    pub fn new(chain: Chain<'a, D, O>, table: &'a TailTable<D>, budget: Budget, tol: Option<(f64, f64)>) -> Self {
        Refiner { chain, table, budget, tol, scratch: Scratch::default() }
    }

    /// Whether the incumbent is collision-free and within the tolerance.
    pub fn reached(&self) -> bool {
        self.chain.within(self.tol)
    }

    /// [`best_tail`] for a prefix that is known to be collision-free.
    fn tail_query(
        &mut self,
        head: &Frame<D>,
        radius: f64,
        tries: usize,
        prefix: Known,
    ) -> Result<Option<(usize, f64)>, Exhausted> {
        best_tail(&self.chain, self.table, &mut self.scratch, &mut self.budget, head, radius, tries, prefix)
    }

    /// Sets prefix modules `changes` and the tail of entry `index`.
    fn apply(&mut self, changes: &[(usize, usize)], index: usize) {
        let first = self.table.first;
        for &(i, j) in changes {
            self.chain.config[i] = j;
        }
        self.table.decode(index, &mut self.chain.config[first..]);
        let from = changes.iter().map(|c| c.0).min().unwrap_or(first);
        self.chain.update_from(from);
    }

    /// The product of the prefix modules `from..first` as they stand.
    fn prefix_after(&self, from: usize) -> Frame<D> {
        let (modules, config) = (self.chain.m.modules(), &self.chain.config);
        (from..self.table.first).rev().fold(Frame::identity(), |g, k| modules[k].frame(config[k]).compose(&g))
    }

    /// [`best_tail`] after a changed prefix ending at `head`, at most
    /// [`SWEEP_TAIL_TRIES`] tails: prefix modules `from..first` in
    /// configurations `pick(chain, k)`, tested once some tail is below `radius`.
    fn offer(
        &mut self,
        head: &Frame<D>,
        radius: f64,
        from: usize,
        pick: impl Fn(&Chain<'a, D, O>, usize) -> usize,
    ) -> Result<Option<(usize, f64)>, Exhausted> {
        let (chain, first) = (&self.chain, self.table.first);
        let base = chain.bases[from];
        let prefix = || chain.segment_free(from, first, &base, |k| pick(chain, k), Earlier::Chain).is_some();
        best_tail(
            chain,
            self.table,
            &mut self.scratch,
            &mut self.budget,
            head,
            radius,
            SWEEP_TAIL_TRIES,
            Prefix::Check(prefix),
        )
    }

    /// Single move `p`: the tail alone (p = 0), or prefix module p - 1 in
    /// every other configuration, each with the best tail; the best is
    /// kept when it improves. True if it did.
    pub fn single_move(&mut self, p: usize) -> Result<bool, Exhausted> {
        let first = self.table.first;
        if p == 0 {
            let head = self.chain.bases[first];
            // A table that holds the whole chain is searched to its end: its
            // first query is then the exact optimum.
            let tries = if first == 0 { usize::MAX } else { SWEEP_TAIL_TRIES };
            let Some((index, _)) = self.tail_query(&head, self.chain.value - TIE, tries, Known::Chain)? else {
                return Ok(false);
            };
            self.apply(&[], index);
            return Ok(true);
        }
        let i = p - 1;
        let modules = self.chain.m.modules();
        let after = self.prefix_after(i + 1);
        let mut best = None;
        let mut radius = self.chain.value - TIE;
        let base = self.chain.bases[i];
        for j in 0..modules[i].n_configs() {
            if j == self.chain.config[i] {
                continue;
            }
            if !self.budget.spend(1) {
                return Err(Exhausted);
            }
            let head = base.compose(modules[i].frame(j)).compose(&after);
            let pick = |chain: &Chain<'a, D, O>, k| if k == i { j } else { chain.config[k] };
            if let Some((index, d)) = self.offer(&head, radius, i, pick)? {
                best = Some((j, index));
                radius = d - TIE;
            }
        }
        let Some((j, index)) = best else { return Ok(false) };
        self.apply(&[(i, j)], index);
        Ok(true)
    }

    /// The number of pairs of prefix modules.
    pub fn pairs(&self) -> usize {
        let first = self.table.first;
        first * first.saturating_sub(1) / 2
    }

    /// Pair `p` of prefix modules (`i1 < i2`, in the order i1 outer, i2
    /// inner, both ascending), both changed, every `(a, b)` with a ≠ the
    /// current configuration of i1 and b ≠ that of i2 (a outer), with the
    /// best tail: the pair's best is kept when it improves. True if it did.
    pub fn pair_move(&mut self, p: usize) -> Result<bool, Exhausted> {
        let first = self.table.first;
        let (mut i1, mut rest) = (0, p);
        while rest >= first - i1 - 1 {
            rest -= first - i1 - 1;
            i1 += 1;
        }
        let i2 = i1 + 1 + rest;
        let modules = self.chain.m.modules();
        let config = &self.chain.config;
        let middle = (i1 + 1..i2).fold(Frame::identity(), |g, k| g.compose(modules[k].frame(config[k])));
        let after = self.prefix_after(i2 + 1);
        let base = self.chain.bases[i1];
        let (c1, c2) = (self.chain.config[i1], self.chain.config[i2]);
        let heads: Vec<(usize, Frame<D>)> = (0..modules[i1].n_configs())
            .filter(|&a| a != c1)
            .map(|a| (a, base.compose(modules[i1].frame(a)).compose(&middle)))
            .collect();
        let tails: Vec<(usize, Frame<D>)> = (0..modules[i2].n_configs())
            .filter(|&b| b != c2)
            .map(|b| (b, modules[i2].frame(b).compose(&after)))
            .collect();
        let mut best = None;
        let mut radius = self.chain.value - TIE;
        for &(a, ref x) in &heads {
            for &(b, ref y) in &tails {
                if !self.budget.spend(1) {
                    return Err(Exhausted);
                }
                let head = x.compose(y);
                let pick = |chain: &Chain<'a, D, O>, k| {
                    if k == i1 {
                        a
                    } else if k == i2 {
                        b
                    } else {
                        chain.config[k]
                    }
                };
                if let Some((index, d)) = self.offer(&head, radius, i1, pick)? {
                    best = Some((a, b, index));
                    radius = d - TIE;
                }
            }
        }
        if let Some((a, b, index)) = best {
            self.apply(&[(i1, a), (i2, b)], index);
            return Ok(true);
        }
        Ok(false)
    }

    /// The single moves from the cursor on, in a circle (the tail alone,
    /// then each prefix module in turn), until every one in a row has failed
    /// (the single moves are then at rest) or the tolerance is reached. A
    /// move the budget cuts short is the first tried when the descent
    /// resumes: far from the target one circle costs more than a job's
    /// allowance, and a descent that began its circle again at each resume
    /// would only ever try its first modules.
    pub fn descend_singles(&mut self, cursor: &mut Cursor) -> Result<(), Exhausted> {
        let n = self.table.first + 1;
        while cursor.single_quiet < n {
            if self.reached() {
                return Ok(());
            }
            let p = cursor.single % n;
            let improved = self.single_move(p)?;
            cursor.single = (p + 1) % n;
            cursor.single_quiet = if improved { 0 } else { cursor.single_quiet + 1 };
        }
        cursor.singles_done = true;
        Ok(())
    }

    /// A descent over single and pair moves that may be left and resumed:
    /// the single moves until they are at rest, then the pair moves from the
    /// cursor on, in a circle, the single moves again each time the circle
    /// closes after a pair improved, until every pair in a row has failed
    /// and the single moves are at rest (a local optimum of both
    /// neighbourhoods: the cursor is then settled) or the tolerance is
    /// reached. Every accepted move lowers D by more than the tie margin, so
    /// a descent never revisits a configuration.
    pub fn descend(&mut self, cursor: &mut Cursor) -> Result<(), Exhausted> {
        let n = self.pairs();
        loop {
            if !cursor.singles_done {
                self.descend_singles(cursor)?;
            }
            if cursor.quiet >= n || self.reached() {
                return Ok(());
            }
            let p = cursor.next % n;
            let improved = self.pair_move(p)?;
            cursor.pair_tried(p, n, improved);
        }
    }

    /// [`Refiner::descend`], its pair moves tried `batch` at a time side by
    /// side on the current thread pool, each from the incumbent as it is:
    /// the moves are then taken in order up to the first that improves (the
    /// others, tried from an incumbent that no longer holds, are dropped and
    /// tried again), so the descent, its answer and its evaluations are
    /// exactly those of the descent in turn, on any number of threads.
    pub fn descend_batched(&mut self, cursor: &mut Cursor, batch: usize) -> Result<(), Exhausted> {
        if batch <= 1 || cfg!(not(feature = "parallel")) {
            return self.descend(cursor);
        }
        let n = self.pairs();
        loop {
            if !cursor.singles_done {
                self.descend_singles(cursor)?;
            }
            if cursor.quiet >= n || self.reached() {
                return Ok(());
            }
            // The next pairs, up to where the circle closes or the descent settles.
            let next = cursor.next % n;
            let count = batch.min(n - cursor.quiet).min(n - next);
            let left = self.budget.limit - self.budget.used;
            let tried = self.side_by_side(next..next + count, left);
            for (p, (out, chain, used)) in (next..next + count).zip(tried) {
                let improved = match out {
                    Ok(improved) if self.budget.used + used <= self.budget.limit => {
                        self.budget.used += used;
                        improved
                    }
                    // The budget ends inside this move: as in turn.
                    _ => self.pair_move(p)?,
                };
                if let (true, Some(chain)) = (improved, chain) {
                    self.chain = chain;
                }
                cursor.pair_tried(p, n, improved);
                if improved {
                    break;
                }
            }
        }
    }

    /// Pair moves `pairs`, each tried from the incumbent on a copy of it
    /// within `limit` evaluations, on the current thread pool: whether each
    /// improved, the chain it left if so, and the evaluations it used.
    #[allow(clippy::type_complexity)]
    fn side_by_side(
        &self,
        pairs: std::ops::Range<usize>,
        limit: u64,
    ) -> Vec<(Result<bool, Exhausted>, Option<Chain<'a, D, O>>, u64)> {
        let copies: Vec<(usize, Chain<'a, D, O>)> = pairs.map(|p| (p, self.chain.clone())).collect();
        let (table, tol) = (self.table, self.tol);
        let one = move |(p, chain): (usize, Chain<'a, D, O>)| {
            let mut r = Refiner::new(chain, table, Budget { used: 0, limit }, tol);
            let out = r.pair_move(p);
            let used = r.budget.used;
            (out, (out == Ok(true)).then_some(r.chain), used)
        };
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            copies.into_par_iter().with_max_len(1).map(one).collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            copies.into_iter().map(one).collect()
        }
    }

    /// Moves `count` random prefix modules to random configurations that
    /// keep the chain collision-free (up to `tries` draws; each costs one
    /// evaluation) and re-chooses the tail. False if no draw was free.
    pub fn kick(&mut self, rng: &mut SplitMix64, count: usize, tries: usize) -> Result<bool, Exhausted> {
        let first = self.table.first;
        let count = count.min(first);
        if count == 0 {
            return Ok(false);
        }
        for _ in 0..tries {
            if !self.budget.spend(1) {
                return Err(Exhausted);
            }
            let set = if count == first { (0..first).collect() } else { rng.random_set(0, first, count) };
            let mut config = self.chain.config.clone();
            for &i in &set {
                config[i] = rng.below(self.chain.m.modules()[i].n_configs());
            }
            let lo = set[0];
            let base = self.chain.bases[lo];
            let Some(head) = self.chain.segment_free(lo, first, &base, |k| config[k], Earlier::Chain) else { continue };
            if let Some((index, _)) = self.tail_query(&head, f64::INFINITY, KICK_TAIL_TRIES, Known::Staged)? {
                let changes: Vec<(usize, usize)> = set.iter().map(|&i| (i, config[i])).collect();
                self.apply(&changes, index);
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// Tails a single or pair move's query tries (nearest first) before it takes the prefix
/// as blocked: far from the target many tails are below the radius.
const SWEEP_TAIL_TRIES: usize = 64;

/// Tails a kick tries after its prefix before it draws again.
const KICK_TAIL_TRIES: usize = 64;
