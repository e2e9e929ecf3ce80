//! An occupancy grid from arbitrary bits and sizes: construction either
//! fails with an error or yields a grid that collision queries, real targets
//! and the paper method use, never a panic.
#![no_main]

use dahm_core::flat::{AnyGrid, AnyManipulator, AnyModule};
use dahm_core::Options;
use libfuzzer_sys::fuzz_target;

#[path = "input.rs"]
mod input;
use input::Input;

fuzz_target!(|data: &[u8]| {
    let mut input = Input(data);
    let dim = 2 + (input.byte() % 2) as usize;
    let n = (input.byte() % 24) as usize;
    let half_size = input.length();
    let cells = n.pow(dim as u32);
    let occupancy: Vec<bool> = (0..cells).map(|_| input.byte() % 5 == 0).collect();
    let Ok(grid) = AnyGrid::new(&vec![n; dim], occupancy, half_size) else { return };
    let s = [1.0 / 20.0, 1.5 / 20.0];
    let module = if dim == 2 { AnyModule::vgt(1.0 / 20.0, &s, &s, &s) } else { AnyModule::rps(0.05, 0.05, [&s, &s, &s]) };
    let Ok(module) = module else { return };
    let Ok(m) = AnyManipulator::new(&vec![module; 1 + (input.byte() % 6) as usize]) else { return };
    let config: Vec<i64> = (0..m.n_modules()).map(|_| (input.byte() % 9) as i64).collect();
    let _ = m.first_collision(grid.as_obstacles(), &config);
    let _ = m.penalty(grid.as_obstacles(), &config);
    if let Ok((frames, _)) = m.real_targets(Some(grid.as_obstacles()), 1, input.byte() as u64) {
        let _ = m.solve(&frames, Some(grid.as_obstacles()), &Options { max_loops: 20, ..Options::default() });
    }
});
