//! Arbitrary bytes as a scene `.toml` file, loaded with `lucerna_scene::load`
//! (the file path, so non-UTF-8 bytes reach the loader too) and, when the
//! bytes are UTF-8, with `lucerna_scene::load_toml_str`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "support.rs"]
mod support;

fuzz_target!(|data: &[u8]| {
    support::load_files(&[("input.toml", data)], "input.toml");
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = lucerna_scene::load_toml_str(text, &support::scratch().join("input.toml"));
    }
});
