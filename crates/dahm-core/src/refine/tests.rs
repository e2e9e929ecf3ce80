use super::*;
use crate::grid::ObstacleGrid;
use crate::module::Module;
use crate::targets::real_targets;
use std::time::Instant;
use crate::frame::Frame;

const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

fn run<const D: usize>(m: &Manipulator<D>, grid: &ObstacleGrid<D>, name: &str, budget: Option<u64>, restarts: Option<usize>) {
    let n = 30;
    let targets: Vec<(Frame<D>, Vec<usize>)> = if std::env::var("UNIFORM").is_ok() {
        let mut rng = crate::rng::SplitMix64::new(99);
        let mut out = vec![];
        while out.len() < n {
            let c: Vec<usize> = m.modules().iter().map(|x| rng.below(x.n_configs())).collect();
            if grid.first_collision(m, &c).is_none() { out.push((m.forward(&c), c)); }
        }
        out
    } else { real_targets(m, Some(grid), n, std::env::var("TSEED").map(|s| s.parse().unwrap()).unwrap_or(7)).unwrap() };
    let t0 = Instant::now();
    let _ = crate::solver::solve(m, &targets[0].0, Some(grid), &Options { method: Method::Refine, ..Options::default() });
    let build = t0.elapsed().as_secs_f64();
    let (mut err, mut bad, mut evals, mut times, mut perr, mut errs) = (0.0, 0, 0u64, vec![], 0.0, vec![]);
    for (k, (t, _)) in targets.iter().enumerate() {
        let opts = Options { method: Method::Refine, seed: k as u64, budget, restarts, ..Options::default() };
        let s = crate::solver::solve(m, t, Some(grid), &opts).unwrap();
        let p = crate::solver::solve(m, t, Some(grid), &Options { seed: k as u64, ..Options::default() }).unwrap();
        perr += p.error;
        if s.collision_free { err += s.error; errs.push(s.error) } else { bad += 1 }
        evals += s.evaluations;
        if std::env::var("VERBOSE").is_ok() { println!("  k={k} err {:.5} paper {:.4} free {} paper-free {} evals {}", s.error, p.error, s.collision_free, p.collision_free, s.evaluations); }
        times.push(s.online_seconds);
    }
    times.sort_by(f64::total_cmp);
    errs.sort_by(f64::total_cmp);
    let e = errs.len();
    println!("  errors median {:.5} worst {:?}", errs[e / 2], errs[e.saturating_sub(4)..].iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>());
    println!("{name}: mean err {:.5} (paper {:.4}) bad {bad} evals {} median {:.2} ms max {:.2} ms first {:.1} ms", err / (n - bad) as f64, perr / n as f64, evals / n as u64, times[n / 2] * 1e3, times[n - 1] * 1e3, build * 1e3);
}

#[test]
#[ignore]
fn experiment() {
    let budget = std::env::var("BUDGET").ok().map(|b| b.parse().unwrap());
    let restarts = std::env::var("RESTARTS").ok().map(|b| b.parse().unwrap());
    let vgt = Manipulator::repeat(Module::vgt(0.05, &S, &S, &S).unwrap(), 20).unwrap();
    let rps = Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), 20).unwrap();
    run(&vgt, &ObstacleGrid::<2>::p_field(80, 1.5).unwrap(), "2D P", budget, restarts);
    run(&vgt, &ObstacleGrid::<2>::s_field(80, 1.5).unwrap(), "2D S", budget, restarts);
    run(&rps, &ObstacleGrid::<3>::p_field(80, 1.5).unwrap(), "3D P", budget, restarts);
    run(&rps, &ObstacleGrid::<3>::s_field(80, 1.5).unwrap(), "3D S", budget, restarts);
}
