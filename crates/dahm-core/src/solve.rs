//! One problem solved: the options checked, the method's outcome, then the
//! answer measured (end frame, errors, collision verdict) with the advice
//! about the problem (docs/algorithm.md §6.10).

use std::time::Instant;

use crate::advice::advice;
use crate::error::Result;
use crate::exhaustive::exhaustive;
use crate::frame::{rotation_angle, Frame};
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::paper::paper_loop;
use crate::problem::{Method, Options, Outcome, Solution, Status};
use crate::refine::refine;

/// Solves one problem: a configuration whose end frame is near `target`
/// and, unless the method is inverse kinematics only, that avoids the
/// obstacles.
pub fn solve<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    obstacles: Option<&O>,
    opts: &Options,
) -> Result<Solution<Frame<D>>> {
    opts.check(m.n_modules())?;
    let start = Instant::now();
    let outcome = match opts.method {
        Method::Suthakorn | Method::TwoByTwo | Method::Iteration | Method::Paper | Method::MultiModule => {
            paper_loop(m, target, obstacles, opts)?
        }
        Method::Refine => refine(m, target, obstacles, opts)?,
        Method::Exhaustive => exhaustive(m, target, obstacles, m.metric(opts.l))?,
    };
    Ok(measure(m, target, obstacles, opts, outcome, start))
}

/// The answer of an outcome: its end frame, errors and collision verdict.
fn measure<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    obstacles: Option<&O>,
    opts: &Options,
    outcome: Outcome,
    start: Instant,
) -> Solution<Frame<D>> {
    let config = outcome.config;
    let end_frame = m.forward(&config);
    let collision_free = obstacles.is_none_or(|g| g.first_collision(m, &config).is_none());
    // A status never reads as success for an answer that collides.
    let status = if outcome.status == Status::Ok && !collision_free { Status::Collides } else { outcome.status };
    let position_error = (end_frame.b - target.b).norm();
    let angle_error = rotation_angle(&(end_frame.r.transpose() * target.r));
    let reached = opts.tol.map(|(p, a)| collision_free && position_error <= p && angle_error <= a);
    Solution {
        error: m.metric(opts.l).distance(&end_frame, target),
        position_error,
        angle_error,
        config,
        end_frame,
        target: *target,
        collision_free,
        reached,
        status,
        loops: outcome.loops,
        evaluations: outcome.evaluations,
        online_seconds: start.elapsed().as_secs_f64(),
        trace: outcome.trace.into_steps(),
        warnings: advice(m, target, obstacles),
    }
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
