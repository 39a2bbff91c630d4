//! Arbitrary bytes as a `.glb` file, loaded with `lucerna_scene::load`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "support.rs"]
mod support;

fuzz_target!(|data: &[u8]| {
    support::load_files(&[("input.glb", data)], "input.glb");
});
