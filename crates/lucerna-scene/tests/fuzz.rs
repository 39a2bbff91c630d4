//! Property tests: arbitrary and mutated OBJ, MTL, TOML and glTF input
//! never panics (an error is fine). Fixed seeds, modest case counts.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use lucerna_scene::{inspect, load, load_toml_str};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

/// `cases` per property, or `LUCERNA_FUZZ_CASES` when set (for a longer
/// run by hand; the seeds stay fixed).
fn config(seed: u64, cases: u32) -> Config {
    let cases = std::env::var("LUCERNA_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A fresh scratch folder, removed on drop (also when a case panics, so a
/// failing run leaves nothing in the temp dir).
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch() -> Scratch {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "lucerna-scene-fuzz-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// Writes `files` into a fresh folder, loads and inspects `main`, removes
/// the folder. Returns whether the load succeeded.
fn load_files(files: &[(&str, &[u8])], main: &str) -> bool {
    let scratch = scratch();
    let dir = &scratch.0;
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let path = dir.join(main);
    let loaded = load(&path);
    let _ = inspect(&path);
    if let Ok(l) = &loaded {
        for o in &l.scene.objects {
            assert!(
                o.mesh
                    .normals()
                    .is_some_and(|n| n.iter().all(|v| v.is_finite()))
            );
        }
    }
    loaded.is_ok()
}

fn asset(relative: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/models")
            .join(relative),
    )
    .unwrap()
}

/// Tokens that stress parsers: index edge cases, non-finite numbers,
/// separators, keywords.
const TOKENS: &[&str] = &[
    "0",
    "1",
    "-1",
    "2",
    "-3",
    "7",
    "65535",
    "4294967295",
    "-2147483648",
    "9223372036854775807",
    "-9223372036854775808",
    "1e39",
    "nan",
    "inf",
    "-0",
    "0.5",
    "/",
    "//",
    " ",
    "\n",
    "\r\n",
    "\t",
    "f",
    "v",
    "vn",
    "vt",
    "l",
    "p",
    "o",
    "g",
    "s",
    "usemtl",
    "mtllib",
    "newmtl",
    "Kd",
    "Ns",
    "Ke",
    "null",
    "[]",
    "{}",
    "\"",
    ",",
    ":",
    "[",
    "]",
    "{",
    "}",
    "true",
    "\"spot\"",
    "\"point\"",
    "é",
    "\u{3000}",
    "\u{a0}",
];

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the byte at (position mod len) with a byte.
    Byte(usize, u8),
    /// Insert a token at (position mod len + 1).
    Insert(usize, usize),
    /// Delete up to `n` bytes from (position mod len).
    Delete(usize, usize),
    /// Replace a digit at or after (position mod len) with another digit.
    Digit(usize, u8),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(p, t)| Mutation::Insert(p, t)),
        (any::<usize>(), 1usize..16).prop_map(|(p, n)| Mutation::Delete(p, n)),
        (any::<usize>(), 0u8..10).prop_map(|(p, d)| Mutation::Digit(p, d)),
    ]
}

fn mutate(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        let len = bytes.len().max(1);
        match *m {
            Mutation::Byte(p, b) => {
                if !bytes.is_empty() {
                    bytes[p % len] = b;
                }
            }
            Mutation::Insert(p, t) => {
                let at = (p % len + 1).min(bytes.len());
                bytes.splice(at..at, TOKENS[t].bytes());
            }
            Mutation::Delete(p, n) => {
                let at = p % len;
                let end = (at + n).min(bytes.len());
                if at < end {
                    bytes.drain(at..end);
                }
            }
            Mutation::Digit(p, d) => {
                if let Some(i) = (p % len..bytes.len()).find(|&i| bytes[i].is_ascii_digit()) {
                    bytes[i] = b'0' + d;
                }
            }
        }
    }
    bytes
}

/// A line of OBJ drawn from the statements that matter, with hostile numbers.
fn obj_line() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        (-3.0f32..3.0).prop_map(|x| x.to_string()),
        Just("nan".to_owned()),
        Just("1e39".to_owned()),
        Just("x".to_owned()),
    ];
    let index = prop_oneof![
        (-6i64..8).prop_map(|i| i.to_string()),
        Just(String::new()),
        Just("9223372036854775807".to_owned()),
        Just("-9223372036854775808".to_owned()),
    ];
    let corner =
        (index.clone(), index.clone(), index, 0usize..4).prop_map(|(v, t, n, form)| match form {
            0 => v,
            1 => format!("{v}/{t}"),
            2 => format!("{v}//{n}"),
            _ => format!("{v}/{t}/{n}"),
        });
    prop_oneof![
        4 => proptest::collection::vec(number.clone(), 0..5).prop_map(|n| format!("v {}", n.join(" "))),
        1 => proptest::collection::vec(number.clone(), 0..4).prop_map(|n| format!("vt {}", n.join(" "))),
        2 => proptest::collection::vec(number, 0..4).prop_map(|n| format!("vn {}", n.join(" "))),
        4 => (prop_oneof![Just("f"), Just("l"), Just("p")], proptest::collection::vec(corner, 0..7))
            .prop_map(|(k, c)| format!("{k} {}", c.join(" "))),
        1 => prop_oneof![
            Just("o a".to_owned()),
            Just("g b c".to_owned()),
            Just("s 1".to_owned()),
            Just("s off".to_owned()),
            Just("usemtl red".to_owned()),
            Just("usemtl".to_owned()),
            Just("mtllib m.mtl".to_owned()),
            Just("mtllib".to_owned()),
            Just("# comment".to_owned()),
            Just(String::new()),
        ],
    ]
}

fn mtl_line() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        (0.0f32..2.0).prop_map(|x| x.to_string()),
        Just("nan".to_owned()),
        Just("-1".to_owned()),
        Just("q".to_owned()),
    ];
    (
        prop_oneof![
            Just("newmtl"),
            Just("Ka"),
            Just("Kd"),
            Just("Ks"),
            Just("Ke"),
            Just("Ns"),
            Just("Ni"),
            Just("d"),
            Just("illum"),
            Just("map_Kd"),
        ],
        proptest::collection::vec(number, 0..5),
    )
        .prop_map(|(k, n)| {
            if k == "newmtl" {
                "newmtl red".to_owned()
            } else {
                format!("{k} {}", n.join(" "))
            }
        })
}

proptest! {
    #![proptest_config(config(0x6f626a, 128))]

    #[test]
    fn obj_from_arbitrary_bytes_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        load_files(&[("m.obj", &bytes)], "m.obj");
    }

    #[test]
    fn obj_from_hostile_lines_never_panics(
        lines in proptest::collection::vec(obj_line(), 0..24),
        mtl in proptest::collection::vec(mtl_line(), 0..8),
        crlf in any::<bool>(),
    ) {
        let eol = if crlf { "\r\n" } else { "\n" };
        let obj = lines.join(eol);
        let mtl = mtl.join(eol);
        load_files(&[("m.obj", obj.as_bytes()), ("m.mtl", mtl.as_bytes())], "m.obj");
    }

    #[test]
    fn mutated_cornell_box_never_panics(mutations in proptest::collection::vec(mutation(), 1..6)) {
        let obj = mutate(asset("obj-cornell-box/CornellBox-Original.obj"), &mutations);
        let mtl = asset("obj-cornell-box/CornellBox-Original.mtl");
        load_files(&[("m.obj", &obj), ("CornellBox-Original.mtl", &mtl)], "m.obj");
    }

    #[test]
    fn mutated_mtl_never_panics(mutations in proptest::collection::vec(mutation(), 1..6)) {
        let obj = asset("obj-cornell-box/CornellBox-Original.obj");
        let mtl = mutate(asset("obj-cornell-box/CornellBox-Original.mtl"), &mutations);
        load_files(&[("m.obj", &obj), ("CornellBox-Original.mtl", &mtl)], "m.obj");
    }
}

proptest! {
    #![proptest_config(config(0x746f6d6c, 160))]

    #[test]
    fn toml_from_arbitrary_text_never_panics(text in "[\\[\\]a-z_=\"0-9., \n{}:-]{0,200}") {
        let _ = load_toml_str(&text, Path::new("fuzz.toml"));
    }

    #[test]
    fn mutated_demo_scene_never_panics(mutations in proptest::collection::vec(mutation(), 1..5)) {
        let bytes = mutate(lucerna_scene::DEMO_TOML.as_bytes().to_vec(), &mutations);
        let text = String::from_utf8_lossy(&bytes);
        let _ = load_toml_str(&text, Path::new("fuzz.toml"));
    }
}

proptest! {
    #![proptest_config(config(0x676c7466, 160))]

    #[test]
    fn gltf_from_arbitrary_bytes_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        load_files(&[("m.gltf", &bytes)], "m.gltf");
        let mut glb = b"glTF\x02\0\0\0".to_vec();
        glb.extend_from_slice(&bytes);
        load_files(&[("m.glb", &glb)], "m.glb");
    }

    #[test]
    fn mutated_gltf_json_never_panics(
        which in 0usize..4,
        mutations in proptest::collection::vec(mutation(), 1..6),
    ) {
        let source = [
            "gltf-Box/glTF-Embedded/Box.gltf",
            "gltf-SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
            "gltf-TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
            "gltf-SimpleMeshes/glTF-Embedded/SimpleMeshes.gltf",
        ][which];
        let bytes = mutate(asset(source), &mutations);
        load_files(&[("m.gltf", &bytes)], "m.gltf");
    }

    #[test]
    fn mutated_glb_never_panics(mutations in proptest::collection::vec(mutation(), 1..6)) {
        let bytes = mutate(asset("gltf-Box/glTF-Binary/Box.glb"), &mutations);
        load_files(&[("m.glb", &bytes)], "m.glb");
    }

    #[test]
    fn mutated_gltf_lights_never_panic(mutations in proptest::collection::vec(mutation(), 1..4)) {
        // The lights and the nodes that use them: a small glTF built around
        // the KHR_lights_punctual block of the shipped lights model.
        let text = r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],
"extensions":{"KHR_lights_punctual":{"lights":[{"type":"directional","intensity":3.14,"color":[1,1,1]},
{"type":"spot","range":10,"intensity":12.5,"color":[1,0,0],"spot":{"innerConeAngle":0.19,"outerConeAngle":0.24}},
{"type":"point"}]}},
"scene":0,"scenes":[{"nodes":[0,1]}],
"nodes":[{"children":[2],"extensions":{"KHR_lights_punctual":{"light":0}}},
{"rotation":[0,0.7071,0,0.7071],"extensions":{"KHR_lights_punctual":{"light":1}}},
{"translation":[1,2,3],"extensions":{"KHR_lights_punctual":{"light":2}}}]}"#.to_owned();
        let bytes = mutate(text.into_bytes(), &mutations);
        load_files(&[("m.gltf", &bytes)], "m.gltf");
    }
}

#[test]
fn the_mutation_harness_mutates() {
    // Negative control: the mutator changes its input, and a mutated file
    // can fail to load (so the properties above are not vacuous).
    let original = asset("gltf-Box/glTF-Embedded/Box.gltf");
    let mutated = mutate(original.clone(), &[Mutation::Delete(0, 1)]);
    assert_ne!(original, mutated);
    assert!(load_files(&[("m.gltf", &original)], "m.gltf"));
    assert!(!load_files(&[("m.gltf", &mutated)], "m.gltf"));
}
