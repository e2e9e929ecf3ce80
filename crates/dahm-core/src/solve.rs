//! One problem solved: the options checked, the method's outcome, then the
//! answer measured (end frame, errors, collision verdict) with the advice
//! about the problem (docs/algorithm.md §6.10).

use std::time::Instant;

use crate::advice::advice;
use crate::error::{invalid, Result};
use crate::exhaustive::exhaustive;
use crate::exhaustive::MAX_CONFIGURATIONS;
use crate::frame::{rotation_angle, Frame};
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::paper::paper_loop;
use crate::problem::{Method, Options, Outcome, Solution, Status};
use crate::refine::refine;
use crate::search::MAX_SET_CANDIDATES;

/// Solves one problem: a configuration whose end frame is near `target`
/// and, unless the method is inverse kinematics only, that avoids the
/// obstacles and (when the options say so) itself.
pub fn solve<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    obstacles: Option<&O>,
    opts: &Options,
) -> Result<Solution<Frame<D>>> {
    opts.check(m.n_modules())?;
    check_sets(m, opts)?;
    check_exhaustive(m, opts)?;
    let start = Instant::now();
    let avoid = Avoid::new(obstacles, opts.avoids_itself());
    let outcome = match opts.method {
        Method::Suthakorn | Method::TwoByTwo | Method::Iteration | Method::Paper | Method::MultiModule => {
            paper_loop(m, target, &avoid, opts)?
        }
        Method::Refine => refine(m, target, &avoid, opts)?,
        Method::Exhaustive => exhaustive(m, target, &avoid, m.metric(opts.l))?,
    };
    measure(m, target, &avoid, opts, outcome, start.elapsed().as_secs_f64())
}

/// Refuses a multi-module k for which even the k modules of fewest
/// configurations make a set search too large (docs/algorithm.md §10), before
/// any work, with a message that gives the limit (not the list of modules).
fn check_sets<const D: usize>(m: &Manipulator<D>, opts: &Options) -> Result<()> {
    if opts.method != Method::MultiModule {
        return Ok(());
    }
    let mut counts: Vec<usize> = m.modules().iter().map(|x| x.n_configs()).collect();
    counts.sort_unstable();
    let within = |k: usize| {
        counts.iter().take(k).try_fold(1usize, |a, &c| a.checked_mul(c).filter(|&t| t <= MAX_SET_CANDIDATES))
    };
    // k is at least 2: when even two modules are too many, no k helps.
    if counts.len() >= 2 && within(2).is_none() {
        return Err(invalid!(
            "method \"multi-module\" cannot run on modules of this many configurations: the two of fewest ({} and \
             {}) make more than {MAX_SET_CANDIDATES} combinations for one search; use method \"paper\" or \"refine\"",
            counts[0],
            counts[1]
        ));
    }
    if within(opts.k).is_none() {
        return Err(invalid!(
            "k = {} pending modules: every search would scan more than {MAX_SET_CANDIDATES} combinations of their \
             configurations; choose a smaller k",
            opts.k
        ));
    }
    Ok(())
}

/// Beyond this many modules, an exhaustive search too large is refused
/// here, its count given as a power of ten: the exhaustive method's own
/// message lists every module's count and the exact product.
const LISTED_MODULES: usize = 32;

/// Refuses method "exhaustive" on a long chain beyond its limit in one
/// short sentence (65536 modules made a message of 190 000 characters).
pub(crate) fn check_exhaustive<const D: usize>(m: &Manipulator<D>, opts: &Options) -> Result<()> {
    if opts.method != Method::Exhaustive || m.n_modules() <= LISTED_MODULES {
        return Ok(());
    }
    let count = m.modules().iter().try_fold(1u64, |a, x| a.checked_mul(x.n_configs() as u64));
    if count.is_none_or(|c| c > MAX_CONFIGURATIONS) {
        let log10: f64 = m.modules().iter().map(|x| (x.n_configs() as f64).log10()).sum();
        return Err(invalid!(
            "method \"exhaustive\" is limited to MAX_CONFIGURATIONS = {MAX_CONFIGURATIONS} configurations (the \
             product of the modules' configuration counts); this manipulator's {} modules have at least 10^{:.0}",
            m.n_modules(),
            log10.floor()
        ));
    }
    Ok(())
}

/// The answer `config` gives, measured as [`solve`] measures a method's
/// (its status `ok` unless it collides): for a method that runs outside
/// the core (the GA), with the evaluations and seconds it spent.
pub fn answer<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    obstacles: Option<&O>,
    opts: &Options,
    config: Vec<usize>,
    (evaluations, seconds): (u64, f64),
) -> Result<Solution<Frame<D>>> {
    opts.check(m.n_modules())?;
    m.check_config(&config)?;
    let avoid = Avoid::new(obstacles, opts.avoids_itself());
    let outcome =
        Outcome { config, status: Status::Ok, loops: 0, evaluations, trace: Default::default(), warnings: Vec::new() };
    measure(m, target, &avoid, opts, outcome, seconds)
}

/// The most pairs of meeting modules a warning names.
const NAMED_PAIRS: usize = 4;

/// The answer of an outcome: its end frame, errors and collision verdicts.
fn measure<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &Options,
    outcome: Outcome,
    seconds: f64,
) -> Result<Solution<Frame<D>>> {
    let config = outcome.config;
    let end_frame = m.forward(&config);
    let collision_free = avoid.obstacles.is_none_or(|g| g.first_collision(m, &config).is_none());
    let meeting = m.self_collisions(&config)?;
    let self_collision_free = meeting.is_empty();
    let free = collision_free && (self_collision_free || !avoid.itself);
    // A status never reads as success for an answer that collides.
    let status = if outcome.status == Status::Ok && !free { Status::Collides } else { outcome.status };
    let position_error = (end_frame.b - target.b).norm();
    let angle_error = rotation_angle(&(end_frame.r.transpose() * target.r));
    let reached = opts.tol.map(|(p, a)| free && position_error <= p && angle_error <= a);
    let mut warnings = advice(m, target, avoid.obstacles);
    if !avoid.itself && !self_collision_free {
        let named: Vec<String> = meeting.iter().take(NAMED_PAIRS).map(|(k, i)| format!("{k} and {i}")).collect();
        let more = meeting.len().saturating_sub(NAMED_PAIRS);
        warnings.push(format!(
            "the answer meets itself: modules {}{} intersect (`self_collision` was off; a built manipulator \
             cannot take this configuration)",
            named.join(", "),
            if more > 0 { format!(" and {more} more pairs") } else { String::new() }
        ));
    }
    warnings.extend(outcome.warnings);
    Ok(Solution {
        error: m.metric(opts.l).distance(&end_frame, target),
        position_error,
        angle_error,
        config,
        end_frame,
        target: *target,
        collision_free,
        self_collision_free,
        reached,
        status,
        loops: outcome.loops,
        evaluations: outcome.evaluations,
        online_seconds: seconds,
        trace: outcome.trace.into_steps(),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::module::Module;
    use crate::problem::StepKind;
    use crate::targets::real_targets;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn vgt(n: usize) -> Manipulator<2> {
        Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), n).unwrap()
    }

    #[test]
    fn ok_answers_are_collision_free_and_traced() {
        let m = vgt(20);
        let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
        for (target, config) in real_targets(&m, Some(&grid), 20, 3).unwrap() {
            assert_eq!(grid.first_collision(&m, &config), None, "real targets are collision-free");
            let s = solve(&m, &target, Some(&grid), &Options::default()).unwrap();
            assert_eq!(s.collision_free, s.status == Status::Ok);
            assert_eq!(s.trace[0].kind, StepKind::InverseKinematics);
            let passes = s.trace.iter().filter(|t| t.kind == StepKind::FirstCollision).count();
            assert_eq!(passes, s.loops);
            assert!((s.error - m.metric(0.1).distance(&m.forward(&s.config), &target)).abs() < 1e-15);
            // The same seed gives the same answer.
            assert_eq!(solve(&m, &target, Some(&grid), &Options::default()).unwrap().config, s.config);
        }
    }

    #[test]
    fn iterations_reduce_the_two_by_two_error() {
        let m = vgt(20);
        let mean_error = |method| {
            let targets = real_targets(&m, None::<&ObstacleGrid<2>>, 30, 9).unwrap();
            let opts = Options { method, ..Options::default() };
            targets.iter().map(|(t, _)| solve(&m, t, None::<&ObstacleGrid<2>>, &opts).unwrap().error).sum::<f64>()
                / 30.0
        };
        let (su, tw, it) = (mean_error(Method::Suthakorn), mean_error(Method::TwoByTwo), mean_error(Method::Iteration));
        assert!(it < tw && tw < su, "suthakorn {su}, two-by-two {tw}, iteration {it}");
    }

    #[test]
    fn without_obstacles_one_pass_suffices() {
        let m = vgt(7);
        let (target, _) = real_targets(&m, None::<&ObstacleGrid<2>>, 1, 1).unwrap().remove(0);
        let s = solve(&m, &target, None::<&ObstacleGrid<2>>, &Options::default()).unwrap();
        assert_eq!((s.status, s.loops, s.collision_free), (Status::Ok, 1, true));
        let single = vgt(1);
        let (target, config) = real_targets(&single, None::<&ObstacleGrid<2>>, 1, 2).unwrap().remove(0);
        assert_eq!(solve(&single, &target, None::<&ObstacleGrid<2>>, &Options::default()).unwrap().config, config);
    }

    #[test]
    fn with_self_collision_an_ok_answer_never_meets_itself() {
        let m = vgt(20);
        let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
        let (mut ok, mut met_off) = (0, 0);
        for (k, (target, _)) in real_targets(&m, Some(&grid), 30, 11).unwrap().into_iter().enumerate() {
            for method in [Method::Paper, Method::MultiModule, Method::TwoByTwo] {
                let on =
                    Options { method, seed: k as u64, max_loops: 60, self_collision: Some(true), ..Options::default() };
                let s = solve(&m, &target, Some(&grid), &on).unwrap();
                assert_eq!(s.self_collision_free, m.self_collisions(&s.config).unwrap().is_empty());
                if s.status == Status::Ok {
                    assert!(s.collision_free && s.self_collision_free, "{method:?} {k}");
                    ok += 1;
                }
                // Off, an answer says when it meets itself.
                let off = Options { self_collision: Some(false), ..on };
                let s = solve(&m, &target, Some(&grid), &off).unwrap();
                assert_eq!(s.warnings.iter().any(|w| w.contains("meets itself")), !s.self_collision_free);
                met_off += usize::from(!s.self_collision_free && method == Method::Paper);
            }
        }
        assert!(ok > 30, "{ok} ok answers");
        assert!(met_off > 0, "no paper answer met itself: the test shows nothing");
    }

    #[test]
    fn multi_module_on_modules_too_large_for_any_k_says_so() {
        // 40^3 = 64000 configurations a module: two make 4.1e9 combinations, so k = 2 (the least) is refused,
        // by a message that does not advise a smaller k.
        let lengths: Vec<f64> = (0..40).map(|i| 0.05 + 0.025 * i as f64 / 39.0).collect();
        let big = Module::vgt(1.0 / 20.0, &lengths, &lengths, &lengths).unwrap();
        let m = Manipulator::repeat(big, 3).unwrap();
        let target = m.forward(&[1, 2, 3]);
        let opts = Options { method: Method::MultiModule, k: 2, ..Options::default() };
        let e = solve(&m, &target, None::<&ObstacleGrid<2>>, &opts).unwrap_err().to_string();
        assert!(e.contains("cannot run on modules of this many configurations"), "{e}");
        assert!(e.contains("(64000 and 64000)") && e.contains("\"paper\" or \"refine\""), "{e}");
        assert!(!e.contains("smaller k"), "{e}");
    }

    #[test]
    fn a_table_copy_in_another_order_gives_the_same_answers() {
        let vgt = Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap();
        let order = [5, 2, 7, 0, 3, 6, 1, 4];
        let copy = Module::from_table(
            order.iter().map(|&j| *vgt.frame(j)).collect(),
            order.iter().map(|&j| vgt.corners()[j].clone()).collect(),
        )
        .unwrap();
        let (a, b) = (Manipulator::repeat(vgt, 6).unwrap(), Manipulator::repeat(copy, 6).unwrap());
        let grid = ObstacleGrid::<2>::p_field(40, a.l_max()).unwrap();
        let moved = |c: &[usize]| -> Vec<usize> { c.iter().map(|&j| order[j]).collect() };
        for (k, (target, _)) in real_targets(&a, None::<&ObstacleGrid<2>>, 8, 3).unwrap().into_iter().enumerate() {
            for method in [Method::Suthakorn, Method::Exhaustive, Method::Refine] {
                let opts = Options { method, seed: k as u64, ..Options::default() };
                let (x, y) =
                    (solve(&a, &target, Some(&grid), &opts).unwrap(), solve(&b, &target, Some(&grid), &opts).unwrap());
                assert!((x.error - y.error).abs() < 1e-12, "{method:?}: {} vs {}", x.error, y.error);
                if method == Method::Suthakorn {
                    assert_eq!(x.config, moved(&y.config));
                }
            }
        }
    }

    /// Options with `name` set to a value other than its default, for every
    /// option of [`Options`] (the destructuring fails to build when one is added).
    fn changed(name: &str) -> Options {
        let Options {
            method: _,
            iterations: _,
            weight: _,
            seed: _,
            mean: _,
            max_loops: _,
            l: _,
            k: _,
            trace: _,
            tol: _,
            budget: _,
            restarts: _,
            self_collision: _,
            threads: _,
        } = Options::default();
        let d = Options::default();
        match name {
            "iterations" => Options { iterations: 0, ..d },
            "weight" => Options { weight: 20.0, ..d },
            "seed" => Options { seed: 7, ..d },
            "mean" => Options { mean: crate::MeanMode::WorkspaceMean, ..d },
            "max_loops" => Options { max_loops: 2, ..d },
            "l" => Options { l: 3.0, ..d },
            "k" => Options { k: 2, ..d },
            "budget" => Options { budget: Some(300), ..d },
            "restarts" => Options { restarts: Some(1), ..d },
            "threads" => Options { threads: 2, ..d },
            _ => panic!("no changed value for option {name}"),
        }
    }

    /// The options a method may read (all but those read by every method).
    const OPTIONS: [&str; 10] =
        ["iterations", "weight", "seed", "mean", "max_loops", "l", "k", "budget", "restarts", "threads"];

    /// Solutions of a few problems that collide at first (IK answers to
    /// reachable frames, in an S-field), with the time left out.
    fn answers(m: &Manipulator<2>, grid: &ObstacleGrid<2>, opts: Options) -> Vec<Solution<Frame<2>>> {
        let targets = real_targets(m, None::<&ObstacleGrid<2>>, 6, 5).unwrap();
        targets
            .iter()
            .map(|(t, _)| Solution { online_seconds: 0.0, ..solve(m, t, Some(grid), &opts).unwrap() })
            .collect()
    }

    #[test]
    fn a_method_ignores_the_options_it_does_not_list_and_reads_those_it_does() {
        let m = vgt(6);
        let grid = ObstacleGrid::<2>::s_field(40, m.l_max()).unwrap();
        for method in Method::ALL {
            let reads = method.options();
            assert!(reads.iter().all(|o| OPTIONS.contains(o)), "{method:?} lists an unknown option");
            let base = answers(&m, &grid, Options { method, ..Options::default() });
            for name in OPTIONS {
                let opts = Options { method, ..changed(name) };
                let other = answers(&m, &grid, opts);
                if !reads.contains(&name) {
                    assert_eq!(other, base, "{method:?} does not list {name}, yet {name} changed an answer");
                } else if name != "threads" {
                    // threads is read but never changes an answer (docs/algorithm.md §11.5).
                    assert_ne!(other, base, "{method:?} lists {name}, yet no answer changed with it");
                }
            }
        }
    }

    #[test]
    fn bad_options_are_errors() {
        let m = vgt(3);
        let t = m.forward(&[0, 0, 0]);
        for opts in [
            Options { max_loops: 0, ..Options::default() },
            Options { weight: f64::NAN, ..Options::default() },
            Options { l: -1.0, ..Options::default() },
        ] {
            assert!(solve(&m, &t, None::<&ObstacleGrid<2>>, &opts).is_err());
        }
    }
}
