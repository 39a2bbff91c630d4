//! The malformed-input corpus in `assets/bad/` (see its README): every file
//! gives exactly the documented error (or, for a missing MTL or texture, the
//! documented warning note and a default material), never a panic.

use std::path::{Path, PathBuf};

use lucerna_scene::{inspect, load};

fn bad(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/bad")
        .join(name)
}

/// Every corpus file that must fail, with the problem the user is told
/// (the full message is `<path>: <problem>` or `<path>:<line>:<col>: <problem>`).
const ERRORS: &[(&str, &str)] = &[
    (
        "truncated.gltf",
        ":52:1: malformed glTF JSON: EOF while parsing an object",
    ),
    (
        "truncated.glb",
        ": malformed GLB: the header declares 1664 bytes, but the file has 96 (and a GLB needs at least 20)",
    ),
    (
        "bad-base64.gltf",
        ": buffer 0: the data: URI is not valid base64 (Invalid byte 33, offset 8.)",
    ),
    (
        "short-buffer.gltf",
        ": mesh '0' primitive 0: POSITION accessor 1: buffer view 1 (bytes 8..44) overruns buffer 0 (20 bytes)",
    ),
    (
        "accessor-overrun.gltf",
        ": mesh '0' primitive 0: POSITION accessor 1: 3 elements from byte 0 overrun buffer view 1 (24 bytes)",
    ),
    (
        "index-out-of-range.gltf",
        ": mesh '0' primitive 0: triangle 0, corner 2: vertex index 3 is out of range (the mesh has 3 vertices)",
    ),
    (
        "nan-position.gltf",
        ": mesh '0' primitive 0: POSITION 1 is not finite",
    ),
    (
        "cyclic-nodes.gltf",
        ": the node graph has a cycle: node 0 is its own ancestor (through node 1)",
    ),
    (
        "deep-nodes.gltf",
        ": the node hierarchy is deeper than 256 levels",
    ),
    (
        "huge-count.gltf",
        ": mesh '0' primitive 0: POSITION accessor 1: count 2147483648 is over the limit of 268435456",
    ),
    (
        "index-out-of-range.obj",
        ":4:7: face refers to vertex 4, but only 3 vertices are defined before this line",
    ),
    (
        "nan-position.obj",
        ":1:3: non-finite vertex position component 'nan'",
    ),
    (
        "vertex-zero.obj",
        ":4:3: face refers to vertex 0 (OBJ indices start at 1)",
    ),
    (
        "huge-image.toml",
        ":2:9: image width 100000 is over the limit of 16384",
    ),
    (
        "huge-mesh.toml",
        ":3:10: builtin:uv_sphere would have 33546240 triangles, over the limit of 16777216",
    ),
    (
        "typo-key.toml",
        ":3:1: unknown field `hieght`, expected one of `width`, `height`, `background`, `color`, `ssaa`",
    ),
    (
        "wrong-type.toml",
        ":2:9: invalid type: string \"wide\", expected u32",
    ),
    (
        "unknown-method.toml",
        ":2:10: unknown variant `toon`, expected one of `flat`, `gouraud`, `phong`, `adaptive`",
    ),
    (
        "missing-buffer.gltf",
        ": buffer 0: cannot read 'gone.bin': No such file or directory (os error 2)",
    ),
    (
        "bad-magic.glb",
        ": not a GLB file (bad magic \"glTX\", expected \"glTF\")",
    ),
    (
        "device-buffer.gltf",
        ": buffer 0: '%2Fdev%2Fzero' is not a regular file",
    ),
    ("empty.obj", ": the OBJ file has no faces"),
    ("not-utf8.toml", ": not UTF-8 text (byte 21)"),
];

/// Corpus files whose error is in a file they refer to: (the file given,
/// the file the error is in, the problem). The message names both:
/// `<referred file>:<line>:<column> (<role> of <file given>): <problem>`.
const REFERRED_ERRORS: &[(&str, &str, &str, &str)] = &[(
    "malformed-mtl.obj",
    "malformed.mtl",
    "material library",
    ":2:6: malformed MTL: Kd value 'zero' is not a finite number",
)];

/// Corpus files that load with a warning note and the default material.
const WARNINGS: &[(&str, &str)] = &[
    ("missing-mtl.obj", "material library '"),
    ("missing-texture.obj", "textures ignored: "),
    ("missing-texture.gltf", "textures ignored: "),
];

fn load_message(path: &Path) -> String {
    match std::panic::catch_unwind(|| load(path)) {
        Ok(Ok(_)) => panic!("{} loaded", path.display()),
        Ok(Err(e)) => {
            assert_eq!(e.file(), path, "the error names the corpus file");
            e.to_string()
        }
        Err(_) => panic!("{} panicked", path.display()),
    }
}

#[test]
fn every_bad_file_gives_its_documented_error() {
    for (name, problem) in ERRORS {
        let path = bad(name);
        assert!(path.is_file(), "{} is missing", path.display());
        let expected = format!("{}{problem}", path.display());
        assert_eq!(load_message(&path), expected, "{name}");
    }
}

#[test]
fn an_error_in_a_referred_file_names_that_file() {
    for (name, named, role, problem) in REFERRED_ERRORS {
        let path = bad(name);
        let result = std::panic::catch_unwind(|| load(&path));
        let Ok(Err(e)) = result else {
            panic!("{name}: loaded or panicked");
        };
        assert_eq!(e.file(), bad(named), "{name}");
        assert_eq!(e.referred_from(), Some(path.as_path()), "{name}");
        let (position, problem) = problem.split_at(problem.find(": ").unwrap());
        assert_eq!(
            e.to_string(),
            format!(
                "{}{position} ({role} of {}){problem}",
                bad(named).display(),
                path.display()
            ),
            "{name}"
        );
    }
}

#[test]
fn inspect_fails_the_same_way() {
    // `lucerna info` goes through `inspect`: the same files fail there too.
    for (name, _) in ERRORS.iter().filter(|(n, _)| !n.ends_with(".toml")) {
        let path = bad(name);
        let result = std::panic::catch_unwind(|| inspect(&path));
        match result {
            Ok(Err(e)) => assert!(e.to_string().starts_with(&path.display().to_string())),
            Ok(Ok(_)) => panic!("{name}: inspect succeeded"),
            Err(_) => panic!("{name}: inspect panicked"),
        }
    }
}

#[test]
fn missing_mtl_and_textures_warn_and_still_load() {
    for (name, note) in WARNINGS {
        let path = bad(name);
        let loaded = load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            loaded.notes.iter().any(|n| n.contains(note)),
            "{name}: notes {:?}",
            loaded.notes
        );
        assert!(
            loaded.notes.iter().any(|n| n.contains(name)),
            "{name}: the note names the file: {:?}",
            loaded.notes
        );
        assert_eq!(loaded.scene.triangle_count(), 1, "{name}");
    }
    let loaded = load(&bad("missing-mtl.obj")).unwrap();
    assert!(
        loaded.notes[0].contains("gone.mtl") && loaded.notes[0].contains("default materials used"),
        "{:?}",
        loaded.notes
    );
    assert_eq!(
        loaded.scene.objects[0].material,
        lucerna_reflection::Material::default()
    );
    // The MTL that is present is used, only its texture is ignored.
    let loaded = load(&bad("missing-texture.obj")).unwrap();
    assert_eq!(
        loaded.scene.objects[0].material.kd(),
        glam::Vec3::new(0.8, 0.1, 0.1)
    );
}

#[test]
fn every_corpus_file_is_listed_and_documented() {
    let readme = std::fs::read_to_string(bad("README.md")).unwrap();
    let mut listed: Vec<&str> = ERRORS
        .iter()
        .chain(WARNINGS)
        .map(|(n, _)| *n)
        .chain(REFERRED_ERRORS.iter().flat_map(|(n, m, _, _)| [*n, *m]))
        .chain(["missing-texture.mtl", "missing-model.toml"])
        .collect();
    listed.sort_unstable();
    let mut on_disk: Vec<String> = std::fs::read_dir(bad(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "README.md" && n != "make_corpus.py")
        .collect();
    on_disk.sort_unstable();
    assert_eq!(
        listed, on_disk,
        "a corpus file without a test, or vice versa"
    );
    for name in &listed {
        assert!(
            readme.contains(&format!("`{name}`")),
            "{name} missing from README"
        );
    }
}

#[test]
fn a_scene_naming_a_missing_model_points_at_its_line() {
    let path = bad("missing-model.toml");
    let model = bad("gone.obj");
    assert_eq!(
        load_message(&path),
        format!(
            "{}:2:9: model file '{}' not found",
            path.display(),
            model.display()
        )
    );
}

#[test]
fn the_corpus_breaks_only_what_it_says() {
    // Negative control: the generator's good triangle, with the one fault
    // repaired, loads; so each error above comes from that fault alone.
    let text = std::fs::read_to_string(bad("index-out-of-range.gltf")).unwrap();
    let dir = std::env::temp_dir().join(format!("lucerna-bad-corpus-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fixed = dir.join("fixed.gltf");
    let repaired = text
        .replace("AAABAAMAAAAAAAAA", "AAABAAIAAAAAAAAA")
        .replace("\"max\": [\n    3\n   ]", "\"max\": [\n    2\n   ]");
    assert_ne!(repaired, text, "the repair found the bad index");
    std::fs::write(&fixed, &repaired).unwrap();
    let loaded = load(&fixed);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(loaded.map(|l| l.scene.triangle_count()), Ok(1));
    let obj = std::fs::read_to_string(bad("vertex-zero.obj")).unwrap();
    let dir = std::env::temp_dir().join(format!("lucerna-bad-corpus-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fixed = dir.join("fixed.obj");
    std::fs::write(&fixed, obj.replace("f 0 1 2", "f 1 2 3")).unwrap();
    let loaded = load(&fixed);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(loaded.map(|l| l.scene.triangle_count()), Ok(1));
}
