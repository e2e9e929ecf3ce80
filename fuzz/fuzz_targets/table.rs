//! A module table (frames and corners) from arbitrary numbers: construction
//! either fails with an error or yields a module that the paper method and
//! the multi-module method solve with, never a panic.
#![no_main]

use dahm_core::flat::{AnyManipulator, AnyModule};
use dahm_core::{Method, Options};
use libfuzzer_sys::fuzz_target;

#[path = "input.rs"]
mod input;
use input::Input;

fuzz_target!(|data: &[u8]| {
    let mut input = Input(data);
    let dim = 2 + (input.byte() % 2) as usize;
    let configs = 1 + (input.byte() % 6) as usize;
    let side = dim + 1;
    let frames: Vec<f64> = (0..configs * side * side)
        .map(|i| if input.byte() % 3 == 0 { input.length() } else { [1.0, 0.0][(i % side != i / side % side) as usize] })
        .collect();
    let corners: Vec<Vec<f64>> =
        (0..configs).map(|_| (0..dim * (1 + (input.byte() % 4) as usize)).map(|_| input.length()).collect()).collect();
    let Ok(module) = AnyModule::from_table(dim, &frames, &corners) else { return };
    let n = 1 + (input.byte() % 4) as usize;
    let Ok(m) = AnyManipulator::new(&vec![module; n]) else { return };
    let target: Vec<f64> = (0..side * side).map(|_| input.length()).collect();
    for method in [Method::Paper, Method::MultiModule] {
        let opts = Options { method, max_loops: 20, k: n.max(2).min(n), seed: input.byte() as u64, ..Options::default() };
        let _ = m.solve(&target, None, &opts);
    }
});
