//! Arbitrary bytes as a `.obj` file, loaded with `lucerna_scene::load`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "support.rs"]
mod support;

fuzz_target!(|data: &[u8]| {
    support::load_files(&[("input.obj", data)], "input.obj");
});
