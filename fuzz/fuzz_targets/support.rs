//! Shared by every target: write the input into a private scratch folder
//! (the loaders read files, so a model can refer to its MTL or buffers) and
//! load it through the public `lucerna_scene` API. Any result is fine; a
//! panic, a hang or an abort (e.g. an allocation driven by an unchecked
//! count) is a finding.

use std::path::PathBuf;
use std::sync::OnceLock;

/// One folder per fuzzing process, reused by every input.
pub fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("lucerna-cargo-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the scratch folder");
        dir
    })
}

/// Writes `files` (name, bytes) into the scratch folder, then loads and
/// inspects `main`. Returns whether the load succeeded; a successful load
/// must have finite vertex normals on every object.
pub fn load_files(files: &[(&str, &[u8])], main: &str) -> bool {
    let dir = scratch();
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).expect("write a scratch file");
    }
    let path = dir.join(main);
    let loaded = lucerna_scene::load(&path);
    let _ = lucerna_scene::inspect(&path);
    if let Ok(scene) = &loaded {
        for object in &scene.scene.objects {
            let normals = object.mesh.normals().expect("loaded meshes have normals");
            assert!(normals.iter().all(|n| n.is_finite()), "non-finite normal");
        }
    }
    loaded.is_ok()
}
