//! Arbitrary bytes as the material library of a fixed, valid OBJ triangle
//! (`mtllib input.mtl`, `usemtl m`), loaded with `lucerna_scene::load`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "support.rs"]
mod support;

const OBJ: &[u8] = b"mtllib input.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

fuzz_target!(|data: &[u8]| {
    support::load_files(&[("input.mtl", data), ("main.obj", OBJ)], "main.obj");
});
