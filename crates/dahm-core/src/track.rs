//! Tracking a path of targets (docs/algorithm.md §17.7): for each target a
//! goal chosen from the configuration the one before left the manipulator
//! in ([`crate::goal::plan_to_target`]: few switches, comparable error), consecutive
//! goals joined by plans.

use crate::error::Result;
use crate::frame::Frame;
use crate::goal::{plan_to_target, Leg};
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::plan::Sweeper;
use crate::planning::PlanOptions;
use crate::problem::Options;

/// A track: one [`Leg`] per target taken, in order. It stops at the first
/// target that no plan reaches (that one kept, its plan without steps), so
/// it is complete when it holds every target and its last plan is ok.
#[derive(Debug, Clone)]
pub struct Track<const D: usize> {
    /// Per target taken: its goal's answer and the plan to it.
    pub legs: Vec<Leg<D>>,
}

impl<const D: usize> Track<D> {
    /// Whether every leg has a plan.
    pub fn is_ok(&self) -> bool {
        self.legs.iter().all(|leg| leg.plan.is_ok())
    }
}

/// Tracks `targets` from `start`: each target solved by `opts`, its goal
/// chosen toward the configuration before, the plan to it by `plan_opts`.
pub fn track<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    sweeper: &Sweeper<D>,
    obstacles: Option<&O>,
    targets: &[Frame<D>],
    start: &[usize],
    opts: &Options,
    plan_opts: &PlanOptions,
) -> Result<Track<D>> {
    let mut legs: Vec<Leg<D>> = Vec::with_capacity(targets.len());
    let mut here = start.to_vec();
    for target in targets {
        let leg = plan_to_target(m, sweeper, obstacles, target, &here, opts, plan_opts)?;
        let planned = leg.plan.is_ok();
        if planned {
            here = leg.solution.config.clone();
        }
        legs.push(leg);
        if !planned {
            break;
        }
    }
    Ok(Track { legs })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::goal::{toward_start, GOAL_SLACK};
    use crate::grid::ObstacleGrid;
    use crate::module::Module;
    use crate::obstacle::Avoid;
    use crate::problem::Method;
    use crate::solve::solve;
    use crate::targets::real_targets;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn problem() -> (Manipulator<2>, ObstacleGrid<2>, Options) {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 10).unwrap();
        let grid = ObstacleGrid::<2>::p_field(40, 0.8).unwrap();
        let opts = Options { method: Method::Refine, budget: Some(3000), trace: false, ..Options::default() };
        (m, grid, opts)
    }

    fn differing(a: &[usize], b: &[usize]) -> usize {
        a.iter().zip(b).filter(|(x, y)| x != y).count()
    }

    /// A goal chosen toward the start is free and comparable, and never
    /// needs more switches than the method's answer; from the answer
    /// itself nothing moves.
    #[test]
    fn goals_toward_the_start_are_free_comparable_and_no_farther() {
        let (m, grid, opts) = problem();
        let avoid = Avoid::new(Some(&grid), true);
        let sweeper = Sweeper::new(&m);
        let drawn = real_targets(&m, Some(&grid), 12, 5).unwrap();
        let (mut before, mut after) = (0, 0);
        for pair in drawn.chunks_exact(2) {
            let ((target, _), (_, start)) = (&pair[0], &pair[1]);
            let plain = solve(&m, target, Some(&grid), &opts).unwrap();
            assert!(
                plain.collision_free && plain.self_collision_free,
                "refine's answer: {:?}, collision-free {}",
                plain.status,
                plain.collision_free
            );
            let leg = plan_to_target(&m, &sweeper, Some(&grid), target, start, &opts, &PlanOptions::default()).unwrap();
            let goal = &leg.solution.config;
            assert!(avoid.is_free(&m, goal) && leg.solution.status == crate::Status::Ok);
            assert!(
                leg.solution.error <= GOAL_SLACK * plain.error + 1e-12,
                "{} against {}",
                leg.solution.error,
                plain.error
            );
            assert!(differing(goal, start) <= differing(&plain.config, start));
            before += differing(&plain.config, start);
            after += differing(goal, start);
            assert_eq!(toward_start(&m, &avoid, target, &opts, &plain.config, &plain.config), plain.config);
        }
        assert!(after < before, "{after} modules differ from the starts, {before} for the plain answers");
    }

    /// A plan to a target frame makes at most `limit` tests over all its
    /// attempts (the search toward the target, the chosen goal, the
    /// method's answer), besides one per step of a plan found (its steps
    /// merged).
    #[test]
    fn a_plan_to_a_target_keeps_within_its_limit() {
        let (m, grid, opts) = problem();
        let sweeper = Sweeper::new(&m);
        let drawn = real_targets(&m, Some(&grid), 16, 6).unwrap();
        let limit = 40;
        let mut failed = 0;
        for pair in drawn.chunks_exact(2) {
            let ((target, _), (_, start)) = (&pair[0], &pair[1]);
            let plan_opts = PlanOptions { limit, ..PlanOptions::default() };
            let leg = plan_to_target(&m, &sweeper, Some(&grid), target, start, &opts, &plan_opts).unwrap();
            let steps = leg.plan.steps.len() as u64;
            assert!(leg.plan.checks <= limit + steps, "{} tests, limit {limit}, {steps} steps", leg.plan.checks);
            failed += usize::from(!leg.plan.is_ok());
        }
        assert!(failed > 0, "every leg planned within {limit} tests: the limit is not exercised");
    }

    /// Each leg of a track starts where the one before ended and ends at its
    /// goal's answer, which is collision-free.
    #[test]
    fn a_track_joins_its_legs() {
        let (m, grid, opts) = problem();
        let drawn = real_targets(&m, Some(&grid), 5, 8).unwrap();
        let start = drawn[0].1.clone();
        let targets: Vec<Frame<2>> = drawn[1..].iter().map(|(t, _)| *t).collect();
        let sweeper = Sweeper::new(&m);
        let t = track(&m, &sweeper, Some(&grid), &targets, &start, &opts, &PlanOptions::default()).unwrap();
        assert!(!t.legs.is_empty());
        let mut here = start;
        for (k, leg) in t.legs.iter().enumerate() {
            assert_eq!(leg.plan.configs.first(), Some(&here), "leg {k}");
            if !leg.plan.is_ok() {
                assert_eq!(k + 1, t.legs.len(), "a track stops at its first leg without a plan");
                break;
            }
            assert_eq!(leg.plan.configs.last(), Some(&leg.solution.config), "leg {k}");
            assert!(leg.solution.collision_free && leg.solution.self_collision_free);
            here = leg.solution.config.clone();
        }
        assert_eq!(t.is_ok(), t.legs.len() == targets.len() && t.legs.iter().all(|l| l.plan.is_ok()));
        // The same inputs give the same track.
        let again =
            track(&m, &sweeper, Some(&grid), &targets, &t.legs[0].plan.configs[0], &opts, &PlanOptions::default());
        let configs = |t: &Track<2>| t.legs.iter().map(|l| l.plan.configs.clone()).collect::<Vec<_>>();
        assert_eq!(configs(&again.unwrap()), configs(&t));
    }
}
