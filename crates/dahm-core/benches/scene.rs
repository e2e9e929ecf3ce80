//! Criterion benches of scenes of shapes (docs/algorithm.md §13): one
//! module collision query with the grid test and with the exact test, on the
//! paper's fields given as boxes; conservative rasterisation on 256³; and
//! the swept test of one switch (§17.3), grid and exact, with a fresh
//! sweeper (cold) and with its cache warm.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dahm_core::frame::{Rot, Vector};
use dahm_core::plan::Sweeper;
use dahm_core::scene::{Kind, Scene, ShapeSpec};
use dahm_core::{real_targets, Avoid, Frame, Manipulator, Module, ObstacleGrid, Obstacles, SplitMix64};

const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

/// A field's occupied cells as boxes, one per run along the last axis of
/// its 2D section, inset by 1e-6 of a cell (their conservative grid is the field).
fn field_boxes<const D: usize>(grid: &ObstacleGrid<D>) -> Vec<ShapeSpec<D>> {
    let (n, h) = (grid.n(), grid.half_size());
    let d = 2.0 * h / n as f64;
    let occ = grid.occupancy();
    // The 2D field, or the x = 0 slice of the extruded 3D one: [i, j] at i·n + j.
    let section = |i: usize, j: usize| occ[i * n + j];
    let mut out = Vec::new();
    for i in 0..n {
        let mut j = 0;
        while j < n {
            if !section(i, j) {
                j += 1;
                continue;
            }
            let start = j;
            while j < n && section(i, j) {
                j += 1;
            }
            let (lo, hi) = ([-h + i as f64 * d, -h + start as f64 * d], [-h + (i + 1) as f64 * d, -h + j as f64 * d]);
            let mut centre = Vector::<D>::zeros();
            let mut half = Vector::<D>::zeros();
            let off = D - 2; // in 3D the section is (y, z) and the box spans x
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

fn bench_queries<const D: usize>(c: &mut Criterion, name: &str, m: &Manipulator<D>, field: &str, grid: ObstacleGrid<D>)
where
    dahm_core::scene::Geo<D>: dahm_core::scene::Geometry<D>,
{
    let scene = Scene::new(field_boxes(&grid), Frame::identity(), grid.n(), Some(grid.half_size())).unwrap();
    assert_eq!(scene.grid().occupancy(), grid.occupancy(), "the boxes rasterise to the field");
    // Random placements: each module at the base frame of a random chain prefix.
    let mut rng = SplitMix64::new(7);
    let placements: Vec<(Frame<D>, usize)> = (0..512)
        .map(|_| {
            let config: Vec<usize> = (0..m.n_modules()).map(|_| rng.below(8)).collect();
            let i = rng.below(m.n_modules());
            (m.module_frames(&config)[i], config[i])
        })
        .collect();
    let module = &m.modules()[0];
    let mut k = 0;
    c.bench_function(&format!("module query grid {name} {field}-field"), |b| {
        b.iter(|| {
            k = (k + 1) % placements.len();
            black_box(Obstacles::collides(scene.grid(), &placements[k].0, module, placements[k].1))
        })
    });
    c.bench_function(&format!("module query exact {name} {field}-field"), |b| {
        b.iter(|| {
            k = (k + 1) % placements.len();
            black_box(Obstacles::collides(&scene, &placements[k].0, module, placements[k].1))
        })
    });
}

/// The swept test of single switches (a random module to a random state)
/// from 100 free configurations, self-collision on (as plans test them):
/// per 100 switches with a fresh sweeper (certifying each switch, placing
/// and hulling its poses), and with one whose cache is warm.
fn bench_sweeps<const D: usize>(c: &mut Criterion, name: &str, m: &Manipulator<D>, field: &str, grid: ObstacleGrid<D>)
where
    dahm_core::scene::Geo<D>: dahm_core::scene::Geometry<D>,
{
    let scene = Scene::new(field_boxes(&grid), Frame::identity(), grid.n(), Some(grid.half_size())).unwrap();
    let mut rng = SplitMix64::new(8);
    let steps: Vec<(Vec<usize>, usize, usize)> = real_targets(m, Some(&grid), 100, 3)
        .unwrap()
        .into_iter()
        .map(|(_, c)| {
            let i = rng.below(m.n_modules());
            let j = (c[i] + 1 + rng.below(7)) % 8;
            (c, i, j)
        })
        .collect();
    let mut g = c.benchmark_group(format!("sweep 100 switches {name} {field}-field"));
    g.sample_size(10);
    let run = |sweeper: &Sweeper<D>, avoid: &Avoid<'_, D, dyn Obstacles<D>>| {
        for (config, i, j) in &steps {
            black_box(sweeper.sweep(avoid, config, &[(*i, *j)], None).unwrap());
        }
    };
    for (kind, o) in [("grid", &grid as &dyn Obstacles<D>), ("exact", &scene as &dyn Obstacles<D>)] {
        let avoid = Avoid::new(Some(o), true);
        g.bench_function(format!("{kind}, cold"), |b| b.iter(|| run(&Sweeper::new(m), &avoid)));
        let warm = Sweeper::new(m);
        run(&warm, &avoid);
        g.bench_function(format!("{kind}, warm"), |b| b.iter(|| run(&warm, &avoid)));
    }
    g.finish();
}

fn scenes(c: &mut Criterion) {
    let vgt = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 20).unwrap();
    let rps = Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), 20).unwrap();
    bench_queries(c, "2D", &vgt, "P", ObstacleGrid::<2>::p_field(80, 1.5).unwrap());
    bench_queries(c, "2D", &vgt, "S", ObstacleGrid::<2>::s_field(80, 1.5).unwrap());
    bench_queries(c, "3D", &rps, "P", ObstacleGrid::<3>::p_field(80, 1.5).unwrap());
    bench_queries(c, "3D", &rps, "S", ObstacleGrid::<3>::s_field(80, 1.5).unwrap());
    bench_sweeps(c, "2D", &vgt, "P", ObstacleGrid::<2>::p_field(80, 1.5).unwrap());
    bench_sweeps(c, "2D", &vgt, "S", ObstacleGrid::<2>::s_field(80, 1.5).unwrap());
    bench_sweeps(c, "3D", &rps, "P", ObstacleGrid::<3>::p_field(80, 1.5).unwrap());
    bench_sweeps(c, "3D", &rps, "S", ObstacleGrid::<3>::s_field(80, 1.5).unwrap());

    let ball = ShapeSpec {
        kind: Kind::Ball { center: Vector::<3>::new(0.3, 0.3, 0.3), radius: 0.35 },
        pose: Frame::identity(),
    };
    let mut g = c.benchmark_group("rasterise 256^3");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.bench_function("ball (scene: raster + summed-area table)", |b| {
        b.iter(|| black_box(Scene::new(vec![ball.clone()], Frame::identity(), 256, Some(1.0)).unwrap()))
    });
    g.bench_function("summed-area table alone (ObstacleGrid::new)", |b| {
        b.iter(|| black_box(ObstacleGrid::<3>::new(vec![false; 256 * 256 * 256], 256, 1.0).unwrap()))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = scenes
}
criterion_main!(benches);
