use super::*;
use crate::grid::ObstacleGrid;
use crate::module::Module;
use crate::problem::Method;
use crate::solve::solve;
use crate::targets::real_targets;

const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

fn vgt(n: usize) -> Manipulator<2> {
    Manipulator::repeat(Module::vgt(0.05, &S, &S, &S).unwrap(), n).unwrap()
}

fn refine_opts(seed: u64, budget: Option<u64>) -> Options {
    Options { method: Method::Refine, seed, budget, ..Options::default() }
}

#[test]
fn collision_free_within_budget_deterministic_and_never_worse_than_the_paper_start() {
    let m = vgt(20);
    let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
    for (k, (target, _)) in real_targets(&m, Some(&grid), 6, 17).unwrap().into_iter().enumerate() {
        let opts = refine_opts(k as u64, Some(40_000));
        let s = solve(&m, &target, Some(&grid), &opts).unwrap();
        assert_eq!((s.status, s.collision_free, s.self_collision_free), (Status::Ok, true, true));
        assert_eq!(grid.first_collision(&m, &s.config), None);
        assert!(m.self_collisions(&s.config).unwrap().is_empty());
        assert!(s.evaluations <= 40_000);
        assert_eq!(solve(&m, &target, Some(&grid), &opts).unwrap().config, s.config);
        // The first start, exactly as refine runs it: the paper method's own
        // answer, with refine's collision test (the chain itself too).
        let paper = Options { method: Method::Paper, self_collision: Some(true), ..opts };
        let start = solve(&m, &target, Some(&grid), &paper).unwrap().config;
        if grid.first_collision(&m, &start).is_none() && m.self_collisions(&start).unwrap().is_empty() {
            let d = m.metric(0.1).distance(&m.forward(&start), &target);
            assert!(s.error <= d + 1e-12, "{} > {d}", s.error);
        }
    }
}

#[test]
fn small_manipulators_are_solved_exactly() {
    let m = vgt(2);
    let grid = ObstacleGrid::<2>::p_field(40, 0.3).unwrap();
    let metric = m.metric(0.1);
    for (k, config) in [[1, 6], [7, 0], [3, 3]].into_iter().enumerate() {
        let target = m.forward(&config).compose(&m.forward(&[2]));
        let best = (0..64)
            .map(|c| vec![c / 8, c % 8])
            .filter(|c| grid.first_collision(&m, c).is_none())
            .map(|c| metric.distance(&m.forward(&c), &target))
            .fold(f64::INFINITY, f64::min);
        let s = solve(&m, &target, Some(&grid), &refine_opts(k as u64, None)).unwrap();
        assert_eq!(s.status, Status::Ok);
        assert!(s.error <= best + 1e-12, "{} > {best}", s.error);
    }
}

#[test]
fn collides_when_no_configuration_is_free() {
    let m = vgt(6);
    let mut occ = vec![false; 40 * 40];
    for (ix, iy) in [(19, 19), (19, 20), (20, 19), (20, 20)] {
        occ[ix * 40 + iy] = true;
    }
    let grid = ObstacleGrid::<2>::new(occ, 40, 0.5).unwrap();
    let s = solve(&m, &m.forward(&[1, 2, 3, 4, 5, 6]), Some(&grid), &refine_opts(0, Some(10_000))).unwrap();
    assert_eq!((s.status, s.collision_free), (Status::Collides, false));
    assert!(s.evaluations <= 10_000);
}

#[test]
fn tiny_budgets_are_honoured() {
    let m = Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), 9).unwrap();
    let grid = ObstacleGrid::<3>::p_field(36, m.l_max()).unwrap();
    let (target, _) = real_targets(&m, Some(&grid), 1, 3).unwrap().remove(0);
    for budget in [1, 2, 50, 999, 4_000] {
        let s = solve(&m, &target, Some(&grid), &refine_opts(1, Some(budget))).unwrap();
        assert!(s.evaluations <= budget, "{} > {budget}", s.evaluations);
        assert_eq!(s.status == Status::Ok, s.collision_free && s.self_collision_free);
    }
    assert!(solve(&m, &target, Some(&grid), &refine_opts(1, Some(0))).is_err());
    let no_restarts = Options { restarts: Some(0), ..refine_opts(1, None) };
    assert!(solve(&m, &target, Some(&grid), &no_restarts).is_err());
}

#[test]
fn an_unbounded_budget_still_ends_at_a_local_optimum() {
    let m = vgt(8);
    let grid = ObstacleGrid::<2>::s_field(32, 1.2 * m.l_max()).unwrap();
    let (target, _) = real_targets(&m, Some(&grid), 1, 8).unwrap().remove(0);
    // Iterations so large that no paper start fits: the growth starts alone.
    let opts = Options { iterations: usize::MAX / 2, ..refine_opts(2, Some(u64::MAX)) };
    let s = solve(&m, &target, Some(&grid), &opts).unwrap();
    assert_eq!((s.status, s.collision_free), (Status::Ok, true));
    assert!(s.evaluations < u64::MAX);
}

#[test]
fn answers_avoid_the_chain_itself_unless_told_not_to() {
    let m = vgt(20);
    let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
    let (mut met_without, mut differ) = (0, 0);
    for (k, (target, _)) in real_targets(&m, Some(&grid), 12, 5).unwrap().into_iter().enumerate() {
        let with = solve(&m, &target, Some(&grid), &refine_opts(k as u64, Some(40_000))).unwrap();
        assert!(with.self_collision_free && m.self_collisions(&with.config).unwrap().is_empty());
        let off = Options { self_collision: Some(false), ..refine_opts(k as u64, Some(40_000)) };
        let without = solve(&m, &target, Some(&grid), &off).unwrap();
        assert_eq!(without.self_collision_free, m.self_collisions(&without.config).unwrap().is_empty());
        met_without += usize::from(!without.self_collision_free);
        differ += usize::from(with.config != without.config);
        // Off, an answer that meets itself says so.
        assert_eq!(without.warnings.iter().any(|w| w.contains("meets itself")), !without.self_collision_free);
    }
    assert!(differ > 0, "self-collision changed no answer ({met_without} met themselves without it)");
}

#[test]
fn never_worse_than_the_papers_answer_and_never_over_budget_at_any_budget() {
    let m = vgt(20);
    let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
    let (ik, per_loop) = paper_cost(&m, Options::default().iterations);
    let mut compared = 0;
    for (k, (target, _)) in real_targets(&m, Some(&grid), 4, 29).unwrap().into_iter().enumerate() {
        let same_rule =
            Options { method: Method::Paper, seed: k as u64, self_collision: Some(true), ..Options::default() };
        let paper = solve(&m, &target, Some(&grid), &same_rule).unwrap();
        let free = paper.collision_free && paper.self_collision_free;
        for budget in [1, 60, 700, 1_300, 2_000, 4_000, 9_000, 25_000] {
            let s = solve(&m, &target, Some(&grid), &refine_opts(k as u64, Some(budget))).unwrap();
            assert!(s.evaluations <= budget, "{} > {budget}", s.evaluations);
            assert_eq!(s.status == Status::Ok, s.collision_free && s.self_collision_free);
            // A budget that covers the paper's own run (within the share
            // its first start may take) returns it or better.
            let share = (budget / PAPER_SHARE).max(ik + per_loop * (FIRST_LOOPS - 1)).min(budget);
            if free && paper.evaluations <= share {
                assert!(s.error <= paper.error + 1e-15, "budget {budget}: {} > paper's {}", s.error, paper.error);
                compared += 1;
            }
        }
    }
    assert!(compared > 4, "the paper's answer fitted only {compared} times");
}

#[test]
fn the_answer_is_the_same_on_any_number_of_threads() {
    let m = vgt(20);
    let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
    for (k, (target, _)) in real_targets(&m, Some(&grid), 3, 41).unwrap().into_iter().enumerate() {
        let one = solve(&m, &target, Some(&grid), &refine_opts(k as u64, Some(30_000))).unwrap();
        for threads in [2, 3, 0] {
            let many = Options { threads, ..refine_opts(k as u64, Some(30_000)) };
            let s = solve(&m, &target, Some(&grid), &many).unwrap();
            assert_eq!(
                (&s.config, s.evaluations, s.loops),
                (&one.config, one.evaluations, one.loops),
                "{threads} threads"
            );
        }
    }
}

/// The paper method with refine's collision test: its answer, evaluations
/// and whether it is collision-free (obstacles and, if `itself`, the chain).
fn paper_with<const D: usize>(
    m: &Manipulator<D>,
    grid: &ObstacleGrid<D>,
    target: &Frame<D>,
    seed: u64,
    itself: bool,
) -> (f64, u64, bool) {
    let opts = Options { method: Method::Paper, seed, self_collision: Some(itself), ..Options::default() };
    let p = solve(m, target, Some(grid), &opts).unwrap();
    (p.error, p.evaluations, p.collision_free && (p.self_collision_free || !itself))
}

/// Over small budgets and many real targets: wherever the paper method
/// (with refine's collision test) answers collision-free within the
/// budget, refine answers collision-free and no worse; and refine's
/// status says whether its answer is free.
fn sweep_small_budgets<const D: usize>(m: &Manipulator<D>, grid: &ObstacleGrid<D>, seed: u64, itself: bool) -> usize {
    let mut compared = 0;
    for (k, (target, _)) in real_targets(m, Some(grid), 20, seed).unwrap().into_iter().enumerate() {
        let (error, cost, free) = paper_with(m, grid, &target, k as u64, itself);
        for budget in [500, 1_000, 1_500, 2_000, 3_000, 4_000, 5_000] {
            let opts = Options { self_collision: Some(itself), ..refine_opts(k as u64, Some(budget)) };
            let s = solve(m, &target, Some(grid), &opts).unwrap();
            assert!(s.evaluations <= budget, "{} > {budget}", s.evaluations);
            let answer_free = s.collision_free && (s.self_collision_free || !itself);
            assert_eq!(s.status == Status::Ok, answer_free, "target {k}, budget {budget}");
            if free && budget >= cost {
                assert_eq!(s.status, Status::Ok, "target {k}, budget {budget}: the paper's answer ({cost}) is free");
                assert!(s.error <= error + 1e-12, "target {k}, budget {budget}: {} > the paper's {error}", s.error);
                compared += 1;
            }
        }
    }
    compared
}

#[test]
fn small_budgets_that_cover_the_papers_run_return_it_or_better_in_2d() {
    let small = vgt(6);
    let p = ObstacleGrid::<2>::p_field(40, 0.8 * small.l_max()).unwrap();
    let chain = vgt(10);
    let s = ObstacleGrid::<2>::s_field(40, 0.8 * chain.l_max()).unwrap();
    let compared = sweep_small_budgets(&small, &p, 11, true)
        + sweep_small_budgets(&chain, &s, 11, true)
        + sweep_small_budgets(&chain, &s, 12, false);
    assert!(compared > 100, "the paper's answer fitted only {compared} times");
}

#[test]
fn small_budgets_that_cover_the_papers_run_return_it_or_better_in_3d() {
    let rps = |n| Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), n).unwrap();
    let (nine, six) = (rps(9), rps(6));
    let p = ObstacleGrid::<3>::p_field(36, nine.l_max()).unwrap();
    let s = ObstacleGrid::<3>::s_field(36, six.l_max()).unwrap();
    let compared = sweep_small_budgets(&nine, &p, 11, true) + sweep_small_budgets(&six, &s, 11, true);
    assert!(compared > 50, "the paper's answer fitted only {compared} times");
}

/// The shortcuts of the tail query (obstacles before the chain itself, the
/// earlier modules' placed spheres kept, each first tail module tested once
/// per query): the tail it accepts is the nearest of its tries that the
/// whole chain's own tests, run afresh, find free.
#[test]
fn a_memoised_tail_query_accepts_what_the_plain_tests_accept() {
    let m = vgt(20);
    let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
    let metric = m.metric(0.1);
    let table = TailTable::build(&m, TailTable::length(&m), metric);
    let first = table.first;
    let avoid = Avoid::new(Some(&grid), true);
    let targets: Vec<Frame<2>> = real_targets(&m, Some(&grid), 40, 8).unwrap().into_iter().map(|t| t.0).collect();
    let (mut queries, mut rejected) = (0, 0);
    for &start in &targets {
        // A collision-free chain grown to one target (placing module by
        // module: its spheres must follow), queried for the others.
        let mut chain = Chain::new(&m, avoid, start, metric, vec![0; 20]);
        let mut budget = Budget { used: 0, limit: u64::MAX };
        let order = start::Order::Steered(start::Steer::straight());
        if queries == 400 || start::grow(&mut chain, &table, 0, &mut budget, order) != Ok(true) {
            continue;
        }
        assert!(chain.collision_free() && chain.spheres_in_place());
        let mut scratch = moves::Scratch::default();
        for target in &targets {
            chain.target = *target;
            let head = chain.bases[first];
            let hit = moves::best_tail(
                &chain,
                &table,
                &mut scratch,
                &mut budget,
                &head,
                f64::INFINITY,
                64,
                moves::Known::Chain,
            );
            // The same query with the library's whole-chain tests.
            let (mut left, mut tail, mut blocked) = (64, vec![0; 20 - first], false);
            let mut used = 0;
            let plain = table.tree.first_accepted(
                &table.metric,
                &left_divide(&head, target),
                f64::INFINITY,
                &mut Default::default(),
                (&mut used, u64::MAX),
                |index, _| {
                    if left == 0 {
                        blocked = true;
                        return true;
                    }
                    left -= 1;
                    table.decode(index, &mut tail);
                    let config: Vec<usize> = chain.config[..first].iter().chain(&tail).copied().collect();
                    let free = avoid.is_free(&m, &config);
                    rejected += usize::from(!free);
                    free
                },
            );
            let expected = plain.ok().filter(|_| !blocked).map(|p| p.0);
            assert_eq!(hit.unwrap().map(|h| h.0), expected);
            queries += 1;
        }
    }
    // Enough tails met the chain or the obstacles for the memo to matter.
    assert!(queries == 400 && rejected > 1000, "{queries} queries, {rejected} tails rejected");
}

#[test]
fn the_paper_run_inside_refine_is_the_paper_methods_own() {
    let m = vgt(12);
    let grid = ObstacleGrid::<2>::s_field(40, 0.8 * m.l_max()).unwrap();
    for itself in [true, false] {
        let avoid = Avoid::new(Some(&grid), itself);
        for (k, (target, _)) in real_targets(&m, Some(&grid), 10, 3).unwrap().into_iter().enumerate() {
            let opts =
                Options { method: Method::Paper, seed: k as u64, self_collision: Some(itself), ..Options::default() };
            let own = solve(&m, &target, Some(&grid), &opts).unwrap();
            let mut budget = Budget { used: 0, limit: u64::MAX };
            let run = paper_run(&m, &target, &avoid, &opts, u64::MAX, &mut budget).unwrap().unwrap();
            assert_eq!((&run.config, run.loops, budget.used), (&own.config, own.loops, own.evaluations));
            assert!(run.finished);
            // Within exactly its own cost it is the same run; one evaluation
            // less stops it before a step (when it has steps).
            let mut exact = Budget { used: 0, limit: own.evaluations };
            let again = paper_run(&m, &target, &avoid, &opts, own.evaluations, &mut exact).unwrap().unwrap();
            assert_eq!((&again.config, exact.used), (&own.config, own.evaluations));
            if own.loops > 1 {
                let mut short = Budget { used: 0, limit: own.evaluations - 1 };
                let cut = paper_run(&m, &target, &avoid, &opts, u64::MAX, &mut short).unwrap().unwrap();
                assert!(!cut.finished && short.used < own.evaluations);
            }
        }
    }
}

/// The throughput of `threads = 2` against one thread on single hard
/// problems (the benchmark's cases and Table 2 seeds, budget 2·10⁶), the
/// answers the same: run by hand (benches/beyond-results.md), the machine
/// quiet, with
/// `cargo test --release -p dahm-core refine::tests::thread_throughput -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement: minutes, and only meaningful on a quiet machine of 2 cores or more"]
fn thread_throughput() {
    use std::time::Instant;
    fn case<const D: usize>(name: &str, m: &Manipulator<D>, grid: &ObstacleGrid<D>, seed: u64) {
        let count: usize = std::env::var("DAHM_THREAD_TARGETS").ok().and_then(|v| v.parse().ok()).unwrap_or(5);
        let budget = Some(2_000_000);
        let (mut per1, mut per2, mut ratios) = (0.0f64, 0.0f64, Vec::new());
        let (mut ev1, mut ev2) = (0u64, 0u64);
        let targets = real_targets(m, Some(grid), count, seed).unwrap();
        // The tail table is built (and cached) before any time is taken.
        solve(m, &targets[0].0, Some(grid), &refine_opts(0, Some(1_000))).unwrap();
        for (k, (target, _)) in targets.into_iter().enumerate() {
            let run = |threads: usize| {
                let opts = Options { threads, ..refine_opts(k as u64, budget) };
                let t = Instant::now();
                let s = solve(m, &target, Some(grid), &opts).unwrap();
                (s, t.elapsed().as_secs_f64())
            };
            // 1, 2, 2, 1: drift of the machine's load falls on both alike.
            let (a, ta) = run(1);
            let (b, tb) = run(2);
            let (c, tc) = run(2);
            let (d, td) = run(1);
            assert_eq!((&a.config, a.evaluations), (&b.config, b.evaluations));
            assert_eq!((&c.config, &d.config), (&b.config, &a.config));
            let (t1, t2) = (ta + td, tb + tc);
            per1 += t1;
            per2 += t2;
            ev1 += 2 * a.evaluations;
            ev2 += 2 * b.evaluations;
            ratios.push(t1 / t2);
            println!(
                "{name} target {k}: {} evaluations, 1 thread {:.3} s, 2 threads {:.3} s, {:.2}x",
                a.evaluations,
                t1 / 2.0,
                t2 / 2.0,
                t1 / t2
            );
        }
        ratios.sort_by(f64::total_cmp);
        println!(
            "{name}: evaluations per second 1 thread {:.3e}, 2 threads {:.3e}: {:.2}x (median per problem {:.2}x)",
            ev1 as f64 / per1,
            ev2 as f64 / per2,
            (ev2 as f64 / per2) / (ev1 as f64 / per1),
            ratios[ratios.len() / 2]
        );
    }
    let rps = Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), 20).unwrap();
    let vgt20 = vgt(20);
    case("2D P", &vgt20, &ObstacleGrid::<2>::p_field(80, 1.5).unwrap(), 201);
    case("2D S", &vgt20, &ObstacleGrid::<2>::s_field(80, 1.5).unwrap(), 202);
    case("3D P", &rps, &ObstacleGrid::<3>::p_field(80, 1.5).unwrap(), 203);
    case("3D S", &rps, &ObstacleGrid::<3>::s_field(80, 1.5).unwrap(), 204);
}
