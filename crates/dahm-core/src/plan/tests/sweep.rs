//! Swept tests against dense sampling: every step called free is sampled
//! densely with the ordinary zero-margin tests and never collides; steps
//! called not free that really collide exist (the test is not vacuous).

use super::*;
use crate::plan::{sweep, Blocked, Sweep, Sweeper};
use crate::targets::real_targets;

/// A starting configuration and a step from it.
type Case = (Vec<usize>, Vec<(usize, usize)>);

/// Random steps per test.
const STEPS: usize = cases(60, 12);

/// A random step from `config`: one to `most` distinct modules, each to
/// another state, in ascending order.
fn random_step<const D: usize>(
    m: &Manipulator<D>,
    rng: &mut SplitMix64,
    config: &[usize],
    most: usize,
) -> Vec<(usize, usize)> {
    let k = 1 + rng.below(most.min(m.n_modules()));
    let mut modules = rng.random_set(0, m.n_modules(), k);
    modules.sort_unstable();
    modules
        .into_iter()
        .map(|i| {
            let n = m.modules()[i].n_configs();
            (i, (config[i] + 1 + rng.below(n - 1)) % n)
        })
        .collect()
}

/// What a batch of random steps found.
#[derive(Debug, Default)]
struct Tally {
    free: usize,
    blocked: usize,
    /// Blocked steps in which dense sampling finds a real collision.
    really: usize,
    samples: usize,
}

/// Random steps from the starts, in turn.
fn random_steps<const D: usize>(
    m: &Manipulator<D>,
    starts: &[Vec<usize>],
    rng: &mut SplitMix64,
    steps: usize,
    most: usize,
) -> Vec<Case> {
    (0..steps)
        .map(|t| {
            let config = starts[t % starts.len()].clone();
            let step = random_step(m, rng, &config, most);
            (config, step)
        })
        .collect()
}

/// Sweeps each step from its start and checks each one called free by
/// dense sampling.
fn check_steps<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    steps: &[Case],
) -> Tally {
    let sweeper = Sweeper::new(m);
    let mut tally = Tally::default();
    for (config, step) in steps {
        let answer: Sweep = uninterrupted(|| sweeper.sweep(avoid, config, step, None));
        tally.samples += answer.samples;
        let dense = dense_collision(m, avoid, config, step, if answer.is_free() { DENSE } else { cases(400, 60) });
        if answer.is_free() {
            tally.free += 1;
            assert!(dense.is_none(), "called free but collides: {config:?} {step:?} at {dense:?}");
            assert!(answer.clearance > 0.0 || avoid.obstacles.is_some_and(|o| o.resolution().is_some()));
        } else {
            tally.blocked += 1;
            tally.really += usize::from(dense.is_some());
        }
    }
    tally
}

fn vgt_chain(n: usize) -> Manipulator<2> {
    Manipulator::repeat(paper_vgt(), n).unwrap()
}

fn rps_chain(n: usize) -> Manipulator<3> {
    Manipulator::repeat(paper_rps(), n).unwrap()
}

fn starts<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    o: &O,
    count: usize,
    seed: u64,
) -> Vec<Vec<usize>> {
    real_targets(m, Some(o), count, seed).unwrap().into_iter().map(|(_, c)| c).collect()
}

fn assert_useful(t: &Tally, what: &str) {
    println!("{what}: {t:?}");
    assert!(t.free >= 3 && t.really >= 2, "{what}: {t:?}");
}

/// Steps of a 10-module VGT among a random grid.
fn grids_2d(steps: usize) -> Tally {
    let mut rng = SplitMix64::new(21);
    let m = vgt_chain(10);
    let grid: ObstacleGrid<2> = random_grid(&mut rng, 40, m.l_max(), 18);
    let avoid = Avoid::new(Some(&grid), false);
    check_steps(&m, &avoid, &random_steps(&m, &starts(&m, &grid, 6, 1), &mut rng, steps, 3))
}

/// Steps of an 8-module 3-RPS among a random grid.
fn grids_3d(steps: usize) -> Tally {
    let mut rng = SplitMix64::new(22);
    let m = rps_chain(8);
    let grid: ObstacleGrid<3> = random_grid(&mut rng, 24, m.l_max(), 50);
    let avoid = Avoid::new(Some(&grid), false);
    check_steps(&m, &avoid, &random_steps(&m, &starts(&m, &grid, 6, 2), &mut rng, steps, 2))
}

/// Steps of a 10-module VGT among random shapes.
fn shapes_2d(steps: usize) -> Tally {
    let mut rng = SplitMix64::new(23);
    let m = vgt_chain(10);
    let scene: Scene<2> = random_scene(&mut rng, m.l_max(), 12, 0.06);
    let avoid = Avoid::new(Some(&scene), false);
    check_steps(&m, &avoid, &random_steps(&m, &starts(&m, &scene, 6, 3), &mut rng, steps, 3))
}

/// Steps of an 8-module 3-RPS among random shapes.
fn shapes_3d(steps: usize) -> Tally {
    let mut rng = SplitMix64::new(24);
    let m = rps_chain(8);
    let scene: Scene<3> = random_scene(&mut rng, m.l_max() * 0.7, 40, 0.12);
    let avoid = Avoid::new(Some(&scene), false);
    check_steps(&m, &avoid, &random_steps(&m, &starts(&m, &scene, 6, 4), &mut rng, steps, 2))
}

#[test]
fn steps_among_random_grids_2d() {
    assert_useful(&grids_2d(STEPS), "grid 2D");
}

#[test]
fn steps_among_random_grids_3d() {
    assert_useful(&grids_3d(STEPS), "grid 3D");
}

#[test]
fn steps_among_random_shapes_2d() {
    assert_useful(&shapes_2d(STEPS), "exact 2D");
}

#[test]
fn steps_among_random_shapes_3d() {
    assert_useful(&shapes_3d(cases(40, 8)), "exact 3D");
}

/// Steps from chains folded by runs of a turning configuration: half of
/// them random, half of them into a configuration that meets itself (from
/// one that does not, a few modules away).
fn folded_steps<const D: usize>(m: &Manipulator<D>, rng: &mut SplitMix64, longest: usize, count: usize) -> Vec<Case> {
    let mut out = Vec::new();
    while out.len() < count {
        let c = runs(m, rng, longest);
        let meets = m.first_self_collision(&c).unwrap();
        if out.len() % 2 == 0 && meets.is_none() {
            let step = random_step(m, rng, &c, 4);
            out.push((c, step));
        } else if let Some((k, i)) = meets.filter(|_| out.len() % 2 == 1) {
            // Undo a few modules between the two that meet.
            let mut start = c.clone();
            let few = 1 + rng.below(2.min(i - k));
            let changed = rng.random_set(k, i + 1, few);
            for &j in &changed {
                start[j] = rng.below(m.modules()[j].n_configs());
            }
            let mut step: Vec<(usize, usize)> =
                changed.iter().filter(|&&j| start[j] != c[j]).map(|&j| (j, c[j])).collect();
            step.sort_unstable();
            if !step.is_empty() && m.first_self_collision(&start).unwrap().is_none() {
                out.push((start, step));
            }
        }
    }
    out
}

/// Steps of folded chains (a 20-module VGT, a 24-module 3-RPS) against themselves.
fn folded(steps: usize) -> [Tally; 2] {
    let mut rng = SplitMix64::new(25);
    let none: Option<&ObstacleGrid<2>> = None;
    let m = vgt_chain(20);
    let planar = check_steps(&m, &Avoid::new(none, true), &folded_steps(&m, &mut rng, 12, steps));
    let none: Option<&ObstacleGrid<3>> = None;
    // The paper's 3-RPS turns by at most 0.34 rad: a chain closes a loop in about 19 modules.
    let m = rps_chain(24);
    let spatial = check_steps(&m, &Avoid::new(none, true), &folded_steps(&m, &mut rng, 20, steps / 2));
    [planar, spatial]
}

#[test]
fn folded_chains_against_themselves() {
    let [planar, spatial] = folded(cases(60, 16));
    assert_useful(&planar, "self 2D");
    assert_useful(&spatial, "self 3D");
}

/// Steps of table chains: planar links among a grid and against
/// themselves, spatial links among shapes and against themselves.
fn tables(steps: usize) -> [Tally; 2] {
    let mut rng = SplitMix64::new(26);
    let planar = planar_link(0.08, &[-0.8, -0.4, 0.0, 0.4, 0.8]);
    let m = Manipulator::repeat(planar, 8).unwrap();
    let grid: ObstacleGrid<2> = random_grid(&mut rng, 40, m.reach(), 10);
    let avoid = Avoid::new(Some(&grid), true);
    let planar = check_steps(&m, &avoid, &random_steps(&m, &starts(&m, &grid, 6, 5), &mut rng, steps, 2));
    let spatial = spatial_link(0.08, [1.0, 0.3, 0.0], &[-0.8, 0.0, 0.8]);
    let m = Manipulator::repeat(spatial, 6).unwrap();
    let scene: Scene<3> = random_scene(&mut rng, m.reach(), 25, 0.08);
    let avoid = Avoid::new(Some(&scene), true);
    let spatial = check_steps(&m, &avoid, &random_steps(&m, &starts(&m, &scene, 6, 6), &mut rng, steps * 2 / 3, 2));
    [planar, spatial]
}

#[test]
fn table_chains_grid_exact_and_themselves() {
    let [planar, spatial] = tables(cases(60, 14));
    assert_useful(&planar, "planar links, grid and itself");
    assert_useful(&spatial, "spatial links, exact and itself");
}

/// Every scenario with many more steps (run once in release:
/// `cargo test --release -p dahm-core many_steps -- --ignored --nocapture`).
#[test]
#[ignore]
fn many_steps_called_free_never_collide() {
    let n = 400;
    let [a, b] = folded(n);
    let [c, d] = tables(n);
    let all = [grids_2d(n), grids_3d(n), shapes_2d(n), shapes_3d(n), a, b, c, d];
    for (t, what) in
        all.iter().zip(["grid 2D", "grid 3D", "exact 2D", "exact 3D", "self 2D", "self 3D", "tables 2D", "tables 3D"])
    {
        assert_useful(t, what);
    }
    let free: usize = all.iter().map(|t| t.free).sum();
    let really: usize = all.iter().map(|t| t.really).sum();
    println!("{free} steps called free, each sampled {DENSE} times without a collision; {really} steps called blocked really collide");
}

#[test]
fn a_step_from_a_colliding_configuration_is_not_free() {
    let m = vgt_chain(6);
    let occ = vec![true; 16 * 16];
    let grid = ObstacleGrid::<2>::new(occ, 16, 1.0).unwrap();
    let answer = sweep(&m, &Avoid::new(Some(&grid), false), &[0; 6], &[(3, 5)], None).unwrap();
    assert_eq!(answer.blocked, Some(Blocked::Collides { s: 0.0, module: 0, met: Met::Obstacle, certain: true }));
    assert_eq!((answer.samples, answer.clearance), (1, 0.0));
}

#[test]
fn no_obstacles_and_no_self_test_is_free_at_once() {
    let m = vgt_chain(4);
    let none: Option<&ObstacleGrid<2>> = None;
    let answer = sweep(&m, &Avoid::new(none, false), &[0; 4], &[(0, 7), (2, 3)], Some(0.01)).unwrap();
    assert!(answer.is_free() && answer.samples == 0 && answer.clearance == 0.16);
}

#[test]
fn backwards_a_step_gets_the_same_answer() {
    let mut rng = SplitMix64::new(27);
    let m = vgt_chain(10);
    let grid: ObstacleGrid<2> = random_grid(&mut rng, 40, m.l_max(), 18);
    let avoid = Avoid::new(Some(&grid), true);
    let sweeper = Sweeper::new(&m);
    for config in starts(&m, &grid, 10, 7) {
        let step = random_step(&m, &mut rng, &config, 3);
        let forward = uninterrupted(|| sweeper.sweep(&avoid, &config, &step, None));
        let mut end = config.clone();
        let back: Vec<(usize, usize)> = step.iter().map(|&(i, _)| (i, config[i])).collect();
        for &(i, j) in &step {
            end[i] = j;
        }
        let backward = uninterrupted(|| sweeper.sweep(&avoid, &end, &back, None));
        assert_eq!(forward.is_free(), backward.is_free(), "{config:?} {step:?}");
        if forward.is_free() {
            assert_eq!((forward.samples, forward.clearance), (backward.samples, backward.clearance));
        }
        // The same answer from a fresh sweeper: nothing kept changes it.
        assert_eq!(uninterrupted(|| sweep(&m, &avoid, &config, &step, None)), forward);
    }
}

#[test]
fn bad_steps_are_errors() {
    let m = vgt_chain(4);
    let grid = ObstacleGrid::<2>::new(vec![false; 16 * 16], 16, 1.0).unwrap();
    let avoid = Avoid::new(Some(&grid), true);
    let c = [0, 1, 2, 3];
    for (config, step, margin) in [
        (&c[..], &[][..], None),
        (&c[..], &[(2, 0), (1, 0)][..], None),
        (&c[..], &[(1, 0), (1, 2)][..], None),
        (&c[..], &[(4, 0)][..], None),
        (&c[..], &[(1, 8)][..], None),
        (&c[..], &[(1, 1)][..], None),
        (&c[..3], &[(1, 0)][..], None),
        (&[0, 0, 0, 9][..], &[(1, 0)][..], None),
        (&c[..], &[(1, 0)][..], Some(0.0)),
        (&c[..], &[(1, 0)][..], Some(f64::NAN)),
        (&c[..], &[(1, 0)][..], Some(f64::INFINITY)),
    ] {
        assert!(
            matches!(sweep(&m, &avoid, config, step, margin), Err(Error::Invalid(_))),
            "{config:?} {step:?} {margin:?}"
        );
    }
}

#[test]
fn ctrl_c_stops_a_sweep() {
    let m = vgt_chain(20);
    let grid = ObstacleGrid::<2>::p_field(80, 1.5).unwrap();
    let avoid = Avoid::new(Some(&grid), true);
    crate::interrupt::request();
    let stopped = sweep(&m, &avoid, &[7; 20], &[(0, 0)], None);
    crate::interrupt::clear();
    assert_eq!(stopped, Err(Error::Interrupted));
}

#[test]
fn margins_default_to_a_quarter_cell_or_a_tenth_of_a_module() {
    let m = vgt_chain(5);
    let sweeper = Sweeper::new(&m);
    let grid = ObstacleGrid::<2>::new(vec![false; 16 * 16], 16, 1.0).unwrap();
    assert_eq!(sweeper.default_margin(&Avoid::new(Some(&grid), true)), 0.125 / 4.0);
    let none: Option<&ObstacleGrid<2>> = None;
    let size = 2.0 * paper_vgt().radii().iter().fold(0.0f64, |a, &r| a.max(r));
    assert!((sweeper.default_margin(&Avoid::new(none, true)) - size / 10.0).abs() < 1e-15);
}

/// Every module's corners and sphere at `s`, in the base frame.
fn placed<const D: usize>(
    m: &Manipulator<D>,
    config: &[usize],
    step: &[(usize, usize)],
    s: f64,
) -> Vec<(Vec<Vector<D>>, Vector<D>, f64)> {
    let mut base = Frame::<D>::identity();
    let mut out = Vec::new();
    for (i, module) in m.modules().iter().enumerate() {
        let to = step.iter().find(|x| x.0 == i).map_or(config[i], |x| x.1);
        let (g, corners) = module.transition(config[i], to, s).unwrap();
        let centre = g.b / 2.0;
        let radius = corners.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
        out.push((corners.iter().map(|p| base.apply(p)).collect(), base.apply(&centre), radius));
        base = base.compose(&g);
    }
    out
}

#[test]
fn the_chain_bound_holds_for_every_module() {
    let mut rng = SplitMix64::new(28);
    fn check<const D: usize>(m: &Manipulator<D>, rng: &mut SplitMix64) {
        let sweeper = Sweeper::new(m);
        for _ in 0..cases(40, 10) {
            let config: Vec<usize> = (0..m.n_modules()).map(|i| rng.below(m.modules()[i].n_configs())).collect();
            let step = random_step(m, rng, &config, 3);
            let level = rng.below(5) as u32;
            let k = rng.below(1 << level) as u64;
            let growth = sweeper.growth_over(&config, &step, level, k).unwrap();
            let width = 0.5f64.powi(level as i32);
            let mid = placed(m, &config, &step, (k as f64 + 0.5) * width);
            for t in 0..=20 {
                let at = placed(m, &config, &step, (k as f64 + t as f64 / 20.0) * width);
                for i in step[0].0..m.n_modules() {
                    let ((c0, x0, r0), (c1, x1, r1)) = (&mid[i], &at[i]);
                    let moved = c0.iter().zip(c1).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max);
                    let sphere = (x1 - x0).norm() + (r1 - r0);
                    let g = &growth[i];
                    assert!(moved <= g.points * (1.0 + 1e-9) + 1e-12, "module {i}: corners {moved} > {}", g.points);
                    assert!(sphere <= g.sphere * (1.0 + 1e-9) + 1e-12, "module {i}: sphere {sphere} > {}", g.sphere);
                }
            }
        }
    }
    check(&vgt_chain(12), &mut rng);
    check(&rps_chain(10), &mut rng);
    check(&Manipulator::repeat(planar_link(0.08, &[-0.8, 0.0, 0.8, PI]), 8).unwrap(), &mut rng);
    check(&Manipulator::repeat(spatial_link(0.08, [0.2, 1.0, 0.3], &[-0.8, 0.0, 0.9]), 8).unwrap(), &mut rng);
}
