//! Criterion benches of the hot paths: the pair search, the first-collision
//! scan, and whole paper solves in 2D and 3D in both fields.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use dahm_core::bench::{Search, TailTable};
use dahm_core::{real_targets, solve, Frame, Manipulator, MeanMode, Method, Module, ObstacleGrid, Options, SplitMix64};

const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

fn vgt() -> Manipulator<2> {
    Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 20).unwrap()
}

fn rps() -> Manipulator<3> {
    Manipulator::repeat(Module::rps(1.0 / 20.0, 1.0 / 20.0, [&S, &S, &S]).unwrap(), 20).unwrap()
}

fn fields<const D: usize>() -> [(&'static str, ObstacleGrid<D>); 2] {
    [("P", ObstacleGrid::p_field(80, 1.5).unwrap()), ("S", ObstacleGrid::s_field(80, 1.5).unwrap())]
}

/// Solves each of a fixed set of real targets in turn, one per iteration.
fn bench_solves<const D: usize>(c: &mut Criterion, name: &str, m: &Manipulator<D>) {
    for (field, grid) in fields::<D>() {
        let targets: Vec<Frame<D>> = real_targets(m, Some(&grid), 50, 1).unwrap().into_iter().map(|(f, _)| f).collect();
        let mut next = 0;
        c.bench_function(&format!("paper solve {name} {field}-field"), |b| {
            b.iter(|| {
                next = (next + 1) % targets.len();
                let opts = Options { seed: next as u64, ..Options::default() };
                black_box(solve(m, &targets[next], Some(&grid), &opts).unwrap())
            })
        });
    }
}

/// The 80³ field on an n³ grid: each fine cell takes the coarse cell holding
/// its centre, so the obstacles stay where they are whatever n.
fn resampled(coarse: &[bool], m: usize, n: usize) -> ObstacleGrid<3> {
    let to = |i: usize| ((2 * i + 1) * m) / (2 * n);
    let cells = (0..n * n * n).filter(|&i| coarse[(to(i / (n * n)) * m + to(i / n % n)) * m + to(i % n)]);
    ObstacleGrid::from_cells(n, 1.5, cells).unwrap()
}

fn hot_paths(c: &mut Criterion) {
    let (m2, m3) = (vgt(), rps());
    let (frames, _) = real_targets(&m3, None::<&ObstacleGrid<3>>, 1, 3).unwrap().remove(0);
    c.bench_function("two-by-two 3D (10 pair searches)", |b| {
        b.iter(|| {
            let mut s = Search::new(&m3, frames, m3.metric(0.1), MeanMode::ModuleMeans);
            s.two_by_two(&mut SplitMix64::new(5)).unwrap();
            black_box(s.config())
        })
    });
    let (_, decided) = real_targets(&m3, None::<&ObstacleGrid<3>>, 1, 6).unwrap().remove(0);
    c.bench_function("pair search 3D (64 candidates)", |b| {
        let mut s = Search::new(&m3, frames, m3.metric(0.1), MeanMode::ModuleMeans);
        s.set_config(&decided);
        b.iter(|| {
            s.search_pair(black_box(4), black_box(13)).unwrap();
            black_box(s.state[4])
        })
    });
    let (_, config) = real_targets(&m3, None::<&ObstacleGrid<3>>, 1, 4).unwrap().remove(0);
    let coarse = ObstacleGrid::<3>::s_field(80, 1.5).unwrap().occupancy();
    for n in [80, 256, 512] {
        let grid = resampled(&coarse, 80, n);
        eprintln!("S-field at n={n}: {} occupied cells, {} bytes of tables", grid.n_occupied(), grid.memory_bytes());
        c.bench_function(&format!("first collision 3D S-field n={n}"), |b| {
            b.iter(|| black_box(grid.first_collision(&m3, &config)))
        });
    }
    bench_solves(c, "2D VGT", &m2);
    bench_solves(c, "3D 3-RPS", &m3);
    bench_refine(c, "2D VGT", &m2);
    bench_refine(c, "3D 3-RPS", &m3);
}

/// The offline tail table of refine (docs/algorithm.md §11) and whole refine
/// solves with its default budget on S-field real targets.
fn bench_refine<const D: usize>(c: &mut Criterion, name: &str, m: &Manipulator<D>) {
    let t = TailTable::length(m);
    c.bench_function(&format!("refine tail table build {name} (t = {t})"), |b| {
        b.iter(|| black_box(TailTable::build(m, t, m.metric(0.1))))
    });
    let grid = ObstacleGrid::<D>::s_field(80, 1.5).unwrap();
    let targets: Vec<Frame<D>> = real_targets(m, Some(&grid), 20, 2).unwrap().into_iter().map(|(f, _)| f).collect();
    let mut next = 0;
    c.bench_function(&format!("refine solve {name} S-field"), |b| {
        b.iter(|| {
            next = (next + 1) % targets.len();
            let opts = Options { method: Method::Refine, seed: next as u64, ..Options::default() };
            black_box(solve(m, &targets[next], Some(&grid), &opts).unwrap())
        })
    });
}

criterion_group!(benches, hot_paths);
criterion_main!(benches);
