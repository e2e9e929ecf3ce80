//! Transitions: their ends, their symmetry, which switches are possible,
//! and the motion bound against dense samples.

use super::*;
use crate::frame::rotation_angle;
use crate::plan::cache::Switches;

fn pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(move |a| (0..n).filter(move |&b| b != a).map(move |b| (a, b)))
}

/// Modules of both kinds built from actuators and tables, 2D.
fn modules_2d(rng: &mut SplitMix64) -> Vec<Module<2>> {
    let mut out = vec![paper_vgt(), planar_link(0.08, &[-0.6, 0.0, 0.9, PI]), random_vgt(rng), random_vgt(rng)];
    // Different corner counts per configuration.
    let f = |q: f64| Frame { r: rot2(q), b: rot2(q) * Vector::<2>::new(0.0, 0.1) };
    let few = vec![Vector::<2>::zeros(), Vector::<2>::new(0.0, 0.1)];
    let many = vec![
        Vector::<2>::new(-0.01, 0.0),
        Vector::<2>::new(0.01, 0.0),
        Vector::<2>::new(0.0, 0.1),
        Vector::<2>::new(0.02, 0.05),
    ];
    out.push(Module::from_table(vec![f(0.2), f(-1.0)], vec![few, many]).unwrap());
    out
}

fn modules_3d(rng: &mut SplitMix64) -> Vec<Module<3>> {
    vec![paper_rps(), spatial_link(0.08, [1.0, 0.5, 0.0], &[-0.7, 0.0, 1.2, PI]), random_rps(rng), random_rps(rng)]
}

fn ends_are_exact<const D: usize>(module: &Module<D>) {
    for (a, b) in pairs(module.n_configs()) {
        let (g0, c0) = module.transition(a, b, 0.0).unwrap();
        let (g1, c1) = module.transition(a, b, 1.0).unwrap();
        assert_eq!((g0, &c0), (*module.frame(a), &module.corners()[a]), "{a} -> {b} at 0");
        assert_eq!((g1, &c1), (*module.frame(b), &module.corners()[b]), "{a} -> {b} at 1");
    }
}

#[test]
fn the_ends_of_a_switch_are_its_configurations_bit_for_bit() {
    let mut rng = SplitMix64::new(1);
    modules_2d(&mut rng).iter().for_each(ends_are_exact);
    modules_3d(&mut rng).iter().for_each(ends_are_exact);
}

#[test]
fn a_switch_backwards_is_the_same_motion() {
    let mut rng = SplitMix64::new(2);
    let check = |m: &dyn Fn(usize, usize, f64) -> (Vec<f64>, Vec<f64>), n: usize| {
        for (a, b) in pairs(n).take(12) {
            for k in 0..=16 {
                let s = k as f64 / 16.0;
                assert_eq!(m(a, b, s), m(b, a, 1.0 - s), "{a} -> {b} at {s}");
            }
        }
    };
    for module in modules_2d(&mut rng) {
        let f = |a, b, s| {
            let (g, c) = module.transition(a, b, s).unwrap();
            (g.to_homogeneous(), c.iter().flat_map(|p| p.iter().copied()).collect())
        };
        check(&f, module.n_configs());
    }
    for module in modules_3d(&mut rng) {
        let f = |a, b, s| {
            let (g, c) = module.transition(a, b, s).unwrap();
            (g.to_homogeneous(), c.iter().flat_map(|p| p.iter().copied()).collect())
        };
        check(&f, module.n_configs());
    }
}

#[test]
fn every_switch_of_a_vgt_is_possible() {
    // docs/algorithm.md §17.1: each triangle inequality is linear in s.
    let mut rng = SplitMix64::new(3);
    let n = cases(50, 20);
    for _ in 0..cases(25, 8) {
        let module = random_vgt(&mut rng);
        for (a, b) in pairs(module.n_configs()) {
            module.check_switch(a, b).unwrap();
            for k in 0..=n {
                module.transition(a, b, k as f64 / n as f64).unwrap();
            }
        }
    }
}

#[test]
fn rps_switches_are_certified_and_their_samples_are_on_the_branch() {
    let mut rng = SplitMix64::new(4);
    let mut modules = vec![paper_rps()];
    modules.extend((0..cases(6, 2)).map(|_| random_rps(&mut rng)));
    let n = cases(256, 64);
    let (mut certified, mut impossible) = (0, 0);
    for module in &modules {
        let switches = Switches::default();
        for (a, b) in pairs(module.n_configs()).filter(|(a, b)| a < b) {
            let switch = switches.get(module, a, b).unwrap();
            match &switch.profile {
                Ok(_) => certified += 1,
                Err(e) => {
                    assert!(matches!(e, Error::Geometry(_)) && e.to_string().contains(&format!("{a} -> {b}")), "{e}");
                    impossible += 1;
                    continue;
                }
            }
            // Samples follow the certified branch (each checked against its box) and move continuously.
            let mut last: Option<Frame<3>> = None;
            for k in 0..=n {
                let sample = switch.sample(module, k as f64 / n as f64, false).unwrap();
                if let Some(g) = last {
                    assert!((g.b - sample.frame.b).norm() < 0.1 / n as f64, "{a} -> {b} jumps at {k}");
                }
                last = Some(sample.frame);
            }
        }
    }
    // Every switch of the paper's module, and nearly all random ones.
    assert!(certified >= 28 && impossible <= certified / 10, "{certified} certified, {impossible} not");
}

/// The largest distances between the module's poses at any two of `n`
/// instants of `[s0, s1]`: end origins, end frame angles, corners.
fn measured<const D: usize>(module: &Module<D>, a: usize, b: usize, s0: f64, s1: f64, n: usize) -> [f64; 3] {
    let poses: Vec<_> =
        (0..n).map(|k| module.transition(a, b, s0 + (s1 - s0) * k as f64 / (n - 1) as f64).unwrap()).collect();
    let mut worst = [0.0f64; 3];
    for (g, c) in &poses {
        for (h, d) in &poses {
            worst[0] = worst[0].max((g.b - h.b).norm());
            worst[1] = worst[1].max(rotation_angle(&(g.r.transpose() * h.r)));
            // Corners paired by index, the shorter list repeating its last (§17.1).
            let k = c.len().max(d.len());
            let corner = |v: &Vec<Vector<D>>, i: usize| v[i.min(v.len() - 1)];
            worst[2] = (0..k).map(|i| (corner(c, i) - corner(d, i)).norm()).fold(worst[2], f64::max);
        }
    }
    worst
}

fn bound_holds<const D: usize>(module: &Module<D>, rng: &mut SplitMix64, tightness: &mut Vec<f64>) {
    let n = module.n_configs();
    for _ in 0..cases(12, 5) {
        let (a, b) = (rng.below(n), rng.below(n));
        if a == b || module.check_switch(a, b).is_err() {
            continue;
        }
        let (x, y) = (uniform(rng, 0.0, 1.0), uniform(rng, 0.0, 1.0));
        for (s0, s1) in [(x.min(y), x.max(y)), (0.0, 1.0)] {
            let bound = module.motion_bound(a, b, s0, s1).unwrap();
            // Interior instants only: a table's ends may have fewer corners.
            let (t0, t1) = (s0.max(1e-9), s1.min(1.0 - 1e-9));
            let [origin, angle, corners] = measured(module, a, b, t0, t1, 40);
            assert!(
                origin <= bound.origin && angle <= bound.angle + 1e-12 && corners <= bound.corners,
                "{a} -> {b} [{s0}, {s1}]: measured {origin} {angle} {corners}, bound {bound:?}"
            );
            if s1 - s0 > 0.05 && origin > 0.0 {
                tightness.push(bound.origin / origin);
            }
        }
    }
}

#[test]
fn the_motion_bound_is_never_exceeded() {
    let mut rng = SplitMix64::new(5);
    let mut tight = Vec::new();
    for module in modules_2d(&mut rng) {
        bound_holds(&module, &mut rng, &mut tight);
    }
    for module in modules_3d(&mut rng) {
        bound_holds(&module, &mut rng, &mut tight);
    }
    tight.sort_by(f64::total_cmp);
    // Bounds within a small factor of the measured motion (printed with --nocapture).
    println!("origin bound / measured: median {:.3}, worst {:.3}", tight[tight.len() / 2], tight[tight.len() - 1]);
    assert!(tight[tight.len() / 2] < 3.0, "{tight:?}");
}

#[test]
fn a_revolute_table_turns_about_its_joint() {
    // The geodesic between two configurations of a revolute link is the
    // joint's own rotation, the shorter way round.
    let angles = [-0.6, 0.0, 0.9, PI];
    let wrap = |q: f64| {
        if q > PI {
            q - 2.0 * PI
        } else if q <= -PI {
            q + 2.0 * PI
        } else {
            q
        }
    };
    let planar = planar_link(0.08, &angles);
    let spatial = spatial_link(0.08, [1.0, 0.5, 0.0], &angles);
    for (a, b) in pairs(angles.len()) {
        for k in 0..=20 {
            let s = k as f64 / 20.0;
            // A half turn goes the positive way, read from the lower configuration.
            let q = if a < b {
                angles[a] + s * wrap(angles[b] - angles[a])
            } else {
                angles[b] + (1.0 - s) * wrap(angles[a] - angles[b])
            };
            let g = planar.transition(a, b, s).unwrap().0;
            let want = planar_link(0.08, &[q]);
            assert!(
                (g.r - want.frame(0).r).abs().max() < 1e-12 && (g.b - want.frame(0).b).norm() < 1e-12,
                "{a} {b} {s}"
            );
            let g = spatial.transition(a, b, s).unwrap().0;
            let want = spatial_link(0.08, [1.0, 0.5, 0.0], &[q]);
            assert!(
                (g.r - want.frame(0).r).abs().max() < 1e-12 && (g.b - want.frame(0).b).norm() < 1e-12,
                "{a} {b} {s}"
            );
        }
        // Constant speed: the bound is the exact motion.
        let bound = planar.motion_bound(a, b, 0.0, 1.0).unwrap();
        assert!((bound.angle - wrap(angles[b] - angles[a]).abs()).abs() < 1e-9);
    }
}

#[test]
fn corner_lists_of_different_lengths_are_paired_by_index() {
    let mut rng = SplitMix64::new(6);
    let module = modules_2d(&mut rng).pop().unwrap();
    let (_, mid) = module.transition(0, 1, 0.5).unwrap();
    assert_eq!(mid.len(), 4);
    // The shorter list's last corner moves to each extra corner.
    assert_eq!(mid[3], (module.corners()[0][1] + module.corners()[1][3]) / 2.0);
    assert_eq!(module.transition(0, 1, 0.0).unwrap().1.len(), 2);
}

#[test]
fn bad_arguments_are_errors() {
    let m = paper_vgt();
    assert!(m.transition(0, 8, 0.5).is_err());
    assert!(m.transition(9, 0, 0.5).is_err());
    for s in [-0.1, 1.1, f64::NAN] {
        assert!(m.transition(0, 1, s).is_err());
    }
    assert!(m.motion_bound(0, 1, 0.6, 0.4).is_err());
    assert!(m.motion_bound(0, 1, f64::NAN, 0.4).is_err());
    assert!(m.check_switch(0, 8).is_err());
    assert_eq!(m.motion_bound(3, 3, 0.0, 1.0).unwrap(), crate::plan::Motion::default());
}
