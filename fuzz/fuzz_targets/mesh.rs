//! Mesh files (STL, binary or ASCII, and OBJ) of arbitrary bytes: reading
//! them either fails with an error or yields vertices and triangles, never a
//! panic.
#![no_main]

use std::io::Write;

use dahm_core::scene::load_mesh;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, bytes)) = data.split_first() else { return };
    let ext = if which % 2 == 0 { "stl" } else { "obj" };
    let path = std::env::temp_dir().join(format!("dahm-fuzz-{}.{ext}", std::process::id()));
    let Ok(mut file) = std::fs::File::create(&path) else { return };
    if file.write_all(bytes).is_err() {
        return;
    }
    drop(file);
    let _ = load_mesh(&path);
});
