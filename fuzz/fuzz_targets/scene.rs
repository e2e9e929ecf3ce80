//! A scene of shapes from arbitrary numbers (kinds, points, radii, mesh
//! indices, poses): construction either fails with an error or yields a
//! scene that exact and grid collision, real targets and the paper method
//! use, never a panic.
#![no_main]

use dahm_core::flat::{AnyManipulator, AnyModule};
use dahm_core::scene::{AnyScene, Collision, FlatShape};
use dahm_core::Options;
use libfuzzer_sys::fuzz_target;

#[path = "input.rs"]
mod input;
use input::Input;

const KINDS: [&str; 7] = ["box", "ball", "capsule", "convex-hull", "polygon", "mesh", "cone"];

fuzz_target!(|data: &[u8]| {
    let mut input = Input(data);
    let dim = 2 + (input.byte() % 2) as usize;
    let side = dim + 1;
    let identity = |i: usize| if i % side == i / side { 1.0 } else { 0.0 };
    let shapes: Vec<FlatShape> = (0..1 + input.byte() % 3)
        .map(|_| {
            let kind = KINDS[(input.byte() % 7) as usize].to_string();
            let points = (0..dim * (1 + (input.byte() % 6) as usize)).map(|_| input.length()).collect();
            let radius = input.length();
            let triangles = (0..3 * (input.byte() % 5) as usize).map(|_| (input.byte() % 8) as u32).collect();
            let pose =
                (0..side * side).map(|i| if input.byte() % 4 == 0 { input.length() } else { identity(i) }).collect();
            FlatShape { kind, points, radius, triangles, pose }
        })
        .collect();
    let base: Vec<f64> = (0..side * side).map(identity).collect();
    let n = 2 * (1 + (input.byte() % 12) as usize);
    let half_size = if input.byte() % 2 == 0 { None } else { Some(input.length()) };
    let Ok(scene) = AnyScene::new(dim, &shapes, &base, n, half_size) else { return };
    let s = [1.0 / 20.0, 1.5 / 20.0];
    let module = if dim == 2 { AnyModule::vgt(1.0 / 20.0, &s, &s, &s) } else { AnyModule::rps(0.05, 0.05, [&s, &s, &s]) };
    let Ok(module) = module else { return };
    let Ok(m) = AnyManipulator::new(&vec![module; 1 + (input.byte() % 4) as usize]) else { return };
    let config: Vec<i64> = (0..m.n_modules()).map(|_| (input.byte() % 8) as i64).collect();
    for collision in [Collision::Grid, Collision::Exact] {
        let _ = m.first_collision(scene.as_obstacles(collision), &config);
        let _ = m.penalty(scene.as_obstacles(collision), &config);
        let target = m.forward(&config).unwrap_or(base.clone());
        let _ = m.solve(&target, Some(scene.as_obstacles(collision)), &Options { max_loops: 10, ..Options::default() });
    }
});
