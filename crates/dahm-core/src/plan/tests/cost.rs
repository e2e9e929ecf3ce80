//! How many samples a swept test takes on the paper's 20-module
//! manipulators and fields (grid and exact), and how many switches are free:
//! reported in docs/algorithm.md §17.3 (`cargo test --release -p dahm-core
//! sweep_cost -- --ignored --nocapture`). What a test costs in time is the
//! scene bench's (`cargo bench -p dahm-core --bench scene -- sweep`).

use super::*;
use crate::plan::Sweeper;
use crate::targets::real_targets;

/// A field's occupied cells as boxes, one per run along the last axis of
/// its 2D section, inset by 1e-6 of a cell (their conservative grid is the
/// field), as the scene bench makes them.
fn field_boxes<const D: usize>(grid: &ObstacleGrid<D>) -> Vec<ShapeSpec<D>> {
    let (n, h) = (grid.n(), grid.half_size());
    let d = 2.0 * h / n as f64;
    let occ = grid.occupancy();
    let mut out = Vec::new();
    for i in 0..n {
        let mut j = 0;
        while j < n {
            if !occ[i * n + j] {
                j += 1;
                continue;
            }
            let start = j;
            while j < n && occ[i * n + j] {
                j += 1;
            }
            let (lo, hi) = ([-h + i as f64 * d, -h + start as f64 * d], [-h + (i + 1) as f64 * d, -h + j as f64 * d]);
            let (mut centre, mut half) = (Vector::<D>::zeros(), Vector::<D>::zeros());
            let off = D - 2;
            for k in 0..2 {
                centre[off + k] = (lo[k] + hi[k]) / 2.0;
                half[off + k] = (hi[k] - lo[k]) / 2.0 - 1e-6 * d;
            }
            if D == 3 {
                half[0] = h - 1e-6 * d;
            }
            out.push(ShapeSpec { kind: Kind::Box { half }, pose: Frame { r: Rot::<D>::identity(), b: centre } });
        }
    }
    out
}

/// Sweeps single switches (a random module to a random state) from free
/// configurations, twice with one sweeper (cold, then with its cache warm):
/// the warm pass answers as the cold one did.
fn measure<const D: usize, O: Obstacles<D> + ?Sized>(name: &str, m: &Manipulator<D>, o: &O, itself: bool) {
    let avoid = Avoid::new(Some(o), itself);
    let mut rng = SplitMix64::new(8);
    let starts: Vec<Vec<usize>> = real_targets(m, Some(o), 100, 3).unwrap().into_iter().map(|(_, c)| c).collect();
    type Case = (Vec<usize>, Vec<(usize, usize)>);
    let steps: Vec<Case> = starts
        .iter()
        .map(|c| {
            let i = rng.below(m.n_modules());
            (c.clone(), vec![(i, (c[i] + 1 + rng.below(7)) % 8)])
        })
        .collect();
    let sweeper = Sweeper::new(m);
    let pass = || -> Vec<(bool, usize)> {
        steps
            .iter()
            .map(|(c, step)| sweeper.sweep(&avoid, c, step, None).unwrap())
            .map(|a| (a.is_free(), a.samples))
            .collect()
    };
    let cold = pass();
    assert_eq!(pass(), cold, "{name}: the warm cache answers as the cold pass");
    let samples: usize = cold.iter().map(|a| a.1).sum();
    let (free, free_samples) = cold.iter().filter(|a| a.0).fold((0, 0), |(n, s), a| (n + 1, s + a.1));
    println!(
        "{name:<28} self={itself:<5} {:6.1} samples/switch ({:.1} when free), {free}/{} free",
        samples as f64 / steps.len() as f64,
        free_samples as f64 / free.max(1) as f64,
        steps.len()
    );
}

#[test]
#[ignore]
fn sweep_cost() {
    let vgt = Manipulator::repeat(paper_vgt(), 20).unwrap();
    let rps = Manipulator::repeat(paper_rps(), 20).unwrap();
    for (field, g2, g3) in [
        ("P", ObstacleGrid::<2>::p_field(80, 1.5).unwrap(), ObstacleGrid::<3>::p_field(80, 1.5).unwrap()),
        ("S", ObstacleGrid::<2>::s_field(80, 1.5).unwrap(), ObstacleGrid::<3>::s_field(80, 1.5).unwrap()),
    ] {
        let s2 = Scene::new(field_boxes(&g2), Frame::identity(), 80, Some(1.5)).unwrap();
        let s3 = Scene::new(field_boxes(&g3), Frame::identity(), 80, Some(1.5)).unwrap();
        for itself in [false, true] {
            measure(&format!("VGT {field}-field grid"), &vgt, &g2, itself);
            measure(&format!("VGT {field}-field exact"), &vgt, &s2, itself);
            measure(&format!("3-RPS {field}-field grid"), &rps, &g3, itself);
            measure(&format!("3-RPS {field}-field exact"), &rps, &s3, itself);
        }
    }
}
