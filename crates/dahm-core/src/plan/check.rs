//! The chain at an instant of a step, and an independent re-check of a step
//! by dense sampling (docs/algorithm.md §17.5): at evenly spaced instants,
//! each switching module made a one-configuration table module in its pose
//! at that instant, and the chain tested by the ordinary zero-margin tests.
//! It shares nothing with the swept test but the transition itself, so
//! tests and the benchmark use it to confirm the swept test's verdicts; a
//! sample is not a guarantee. The viewer draws a step's instants from the
//! same chain ([`instant`]).

use std::sync::Arc;

use crate::error::{invalid, Result};
use crate::frame::{Frame, Vector};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{obstacle_contacts, Avoid, Met, Obstacles};

/// The chain at instant `s` of the step that switches module `i` of
/// `config` (checked) to state `j` for each `(i, j)` of `switches`: each
/// switching module a one-configuration table module of its pose at `s`, in
/// that configuration (0), the others as they are.
fn chain_at<const D: usize>(
    m: &Manipulator<D>,
    config: &[usize],
    switches: &[(usize, usize)],
    s: f64,
) -> Result<(Manipulator<D>, Vec<usize>)> {
    let mut modules: Vec<Arc<Module<D>>> = m.modules().to_vec();
    let mut c = config.to_vec();
    let mut switched = vec![false; modules.len()];
    for &(i, j) in switches {
        if i >= modules.len() {
            return Err(invalid!("module {i} is out of range ({} modules)", modules.len()));
        }
        if std::mem::replace(&mut switched[i], true) {
            return Err(invalid!("module {i} switches twice in one step"));
        }
        let (frame, corners) = m.modules()[i].transition(config[i], j, s)?;
        modules[i] = Arc::new(Module::from_table(vec![frame], vec![corners])?);
        c[i] = 0;
    }
    Ok((Manipulator::new(modules)?.with_self_gap(m.self_gap())?, c))
}

/// The chain at one instant of a step, and what each of its modules meets.
#[derive(Debug, Clone)]
pub struct Instant<const D: usize> {
    /// Each module's base frame, then the end frame (N + 1).
    pub frames: Vec<Frame<D>>,
    /// Each module's corner points, in its own base frame.
    pub corners: Vec<Vec<Vector<D>>>,
    /// Whether each module meets the obstacles (every module tested).
    pub obstacle: Vec<bool>,
    /// The pairs `(k, i)` of modules that meet (docs/algorithm.md §16), in
    /// ascending order of `(i, k)`; empty unless `avoid.itself`.
    pub meeting: Vec<(usize, usize)>,
}

/// The chain at instant `s` in [0, 1] of the step that switches module `i`
/// of `config` to state `j` for each `(i, j)` of `switches`, as the dense
/// check tests it: its frames, corners and contacts.
pub fn instant<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    config: &[usize],
    switches: &[(usize, usize)],
    s: f64,
) -> Result<Instant<D>> {
    m.check_config(config)?;
    let (chain, c) = chain_at(m, config, switches, s)?;
    let corners = chain.modules().iter().zip(&c).map(|(module, &j)| module.corners()[j].clone()).collect();
    let obstacle = avoid.obstacles.map_or_else(|| vec![false; c.len()], |o| obstacle_contacts(o, &chain, &c));
    let meeting = if avoid.itself { chain.self_collisions(&c)? } else { Vec::new() };
    Ok(Instant { frames: chain.module_frames(&c), corners, obstacle, meeting })
}

/// The first of `n` (at least 2) evenly spaced instants of the step that
/// switches module `i` of `config` to state `j` for each `(i, j)` of
/// `switches` at which the chain collides: `(s, module, what it meets)`.
pub fn dense_collision<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    config: &[usize],
    switches: &[(usize, usize)],
    n: usize,
) -> Result<Option<(f64, usize, Met)>> {
    m.check_config(config)?;
    if n < 2 {
        return Err(invalid!("a dense check needs at least 2 instants, got {n}"));
    }
    let Some(first) = switches.iter().map(|s| s.0).min() else {
        return Err(invalid!("a step switches at least one module"));
    };
    for k in 0..n {
        crate::interrupt::check()?;
        let s = k as f64 / (n - 1) as f64;
        let (at_s, c) = chain_at(m, config, switches, s)?;
        if let Some(o) = avoid.obstacles {
            let frames = at_s.module_frames(&c);
            if let Some(i) = (first..c.len()).find(|&i| o.collides(&frames[i], &at_s.modules()[i], c[i])) {
                return Ok(Some((s, i, Met::Obstacle)));
            }
        }
        if avoid.itself {
            if let Some((k, i)) = at_s.first_self_collision(&c)? {
                return Ok(Some((s, i, Met::Module(k))));
            }
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::rng::SplitMix64;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn random_config(m: &Manipulator<2>, rng: &mut SplitMix64) -> Vec<usize> {
        m.modules().iter().map(|module| rng.below(module.n_configs())).collect()
    }

    /// At s = 0 and 1 an instant is the configurations' own chain, and the
    /// first of n instants that collides is the dense check's.
    #[test]
    fn an_instant_is_the_chain_the_dense_check_tests() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 24).unwrap();
        let grid = ObstacleGrid::<2>::s_field(64, m.reach()).unwrap();
        let avoid = Avoid::new(Some(&grid), true);
        let mut rng = SplitMix64::new(11);
        let (mut hits, mut meetings) = (0, 0);
        for _ in 0..60 {
            let config = random_config(&m, &mut rng);
            let to = random_config(&m, &mut rng);
            let first = rng.below(20);
            let switches: Vec<(usize, usize)> = (first..first + 1 + rng.below(4)).map(|i| (i, to[i])).collect();
            let mut after = config.clone();
            for &(i, j) in &switches {
                after[i] = j;
            }
            for (s, c) in [(0.0, &config), (1.0, &after)] {
                let at = instant(&m, &avoid, &config, &switches, s).unwrap();
                assert_eq!(at.frames, m.module_frames(c));
                for (i, corners) in at.corners.iter().enumerate() {
                    assert_eq!(corners, &m.modules()[i].corners()[c[i]]);
                }
                assert_eq!(at.obstacle, obstacle_contacts(&grid, &m, c));
                assert_eq!(at.meeting, m.self_collisions(c).unwrap());
            }
            let n = 9;
            let seen = (0..n).find_map(|k| {
                let s = k as f64 / (n - 1) as f64;
                let at = instant(&m, &avoid, &config, &switches, s).unwrap();
                meetings += usize::from(!at.meeting.is_empty());
                let hit = (first..m.n_modules()).find(|&i| at.obstacle[i]).map(|i| (s, i, Met::Obstacle));
                hit.or_else(|| at.meeting.first().map(|&(k, i)| (s, i, Met::Module(k))))
            });
            hits += usize::from(seen.is_some());
            assert_eq!(seen, dense_collision(&m, &avoid, &config, &switches, n).unwrap());
        }
        // Both outcomes and both kinds of contact were met.
        assert!(hits > 0 && hits < 60 && meetings > 0, "{hits} {meetings}");
    }

    #[test]
    fn an_instant_refuses_a_step_it_cannot_take() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 4).unwrap();
        let avoid = Avoid::<2, ObstacleGrid<2>>::new(None, true);
        let config = [0, 1, 2, 3];
        let message =
            |switches: &[(usize, usize)], s: f64| instant(&m, &avoid, &config, switches, s).unwrap_err().to_string();
        assert!(message(&[(4, 0)], 0.5).contains("module 4 is out of range (4 modules)"));
        assert!(message(&[(1, 0), (1, 2)], 0.5).contains("module 1 switches twice in one step"));
        assert!(message(&[(1, 0)], 1.5).contains("1.5"));
        assert!(message(&[(1, 8)], 0.5).contains("got 1 and 8"));
        assert!(instant(&m, &avoid, &[0, 1, 2, 8], &[(1, 0)], 0.5).is_err());
    }
}
