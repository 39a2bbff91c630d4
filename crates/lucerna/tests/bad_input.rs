//! Bad input through the binary: every file of the `assets/bad/` corpus
//! fails with one `error:` line naming it, never a panic, never a hang, and
//! never costs the user a file (no partial output, no temporary file, an
//! existing output left as it was, the input never overwritten).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs the binary in `dir`, killing it (and failing) after `limit`.
fn lucerna_within(args: &[&str], dir: &Path, limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_lucerna"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "lucerna {args:?} still running after {limit:?}; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn lucerna(args: &[&str], dir: &Path) -> Output {
    lucerna_within(args, dir, Duration::from_secs(60))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn bad(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/bad")
        .join(name)
        .canonicalize()
        .unwrap_or_else(|e| panic!("assets/bad/{name}: {e}"))
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort_unstable();
    names
}

/// Corpus files that must not render (see `assets/bad/README.md`).
const FAILING: &[&str] = &[
    "truncated.gltf",
    "truncated.glb",
    "bad-base64.gltf",
    "short-buffer.gltf",
    "accessor-overrun.gltf",
    "index-out-of-range.gltf",
    "nan-position.gltf",
    "cyclic-nodes.gltf",
    "deep-nodes.gltf",
    "huge-count.gltf",
    "index-out-of-range.obj",
    "nan-position.obj",
    "vertex-zero.obj",
    "huge-image.toml",
    "huge-mesh.toml",
    "typo-key.toml",
    "wrong-type.toml",
    "unknown-method.toml",
    "missing-model.toml",
    "missing-buffer.gltf",
    "device-buffer.gltf",
    "bad-magic.glb",
    "empty.obj",
    "not-utf8.toml",
];

/// Asserts a clean failure: exit status 1, exactly one `error:` line and it
/// names `name`, any other lines are `note:`s, no panic.
fn assert_clean_failure(o: &Output, name: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(errors.len(), 1, "{name}: {err}");
    assert!(errors[0].contains(name), "{name}: {err}");
    assert!(
        err.lines()
            .all(|l| l.starts_with("error: ") || l.starts_with("note: ")),
        "{name}: {err}"
    );
}

#[test]
fn every_bad_file_fails_with_one_error_line_and_writes_nothing() {
    for name in FAILING {
        let input = bad(name);
        let dir = tempfile::tempdir().unwrap();
        for command in ["render", "compare"] {
            let o = lucerna(
                &[command, input.to_str().unwrap(), "-o", "out.png"],
                dir.path(),
            );
            assert_clean_failure(&o, name);
            assert_eq!(
                entries(dir.path()),
                Vec::<String>::new(),
                "{command} {name} left files behind"
            );
        }
        let o = lucerna(&["info", input.to_str().unwrap()], dir.path());
        if !name.ends_with(".toml") {
            assert_clean_failure(&o, name);
        }
    }
}

#[test]
fn an_error_in_a_referred_mtl_names_the_mtl_and_writes_nothing() {
    // `malformed-mtl.obj` is fine; its `malformed.mtl` is not: the one
    // `error:` line names the MTL (the file with the problem) and the OBJ
    // that refers to it.
    let input = bad("malformed-mtl.obj");
    let mtl = bad("malformed.mtl");
    let dir = tempfile::tempdir().unwrap();
    for command in ["render", "compare", "info"] {
        let mut args = vec![command, input.to_str().unwrap()];
        if command != "info" {
            args.extend(["-o", "out.png"]);
        }
        let o = lucerna(&args, dir.path());
        assert_clean_failure(&o, "malformed.mtl");
        assert_eq!(
            stderr(&o).trim_end(),
            format!(
                "error: {}:2:6 (material library of {}): malformed MTL: Kd value 'zero' is not a finite number",
                mtl.display(),
                input.display()
            ),
            "{command}"
        );
        assert_eq!(entries(dir.path()), Vec::<String>::new(), "{command}");
    }
}

#[test]
fn an_existing_output_survives_a_failed_render() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    std::fs::write(&out, b"the user's previous image").unwrap();
    for name in ["truncated.glb", "nan-position.obj", "typo-key.toml"] {
        let input = bad(name);
        let o = lucerna(
            &["render", input.to_str().unwrap(), "-o", "out.png"],
            dir.path(),
        );
        assert_clean_failure(&o, name);
        assert_eq!(std::fs::read(&out).unwrap(), b"the user's previous image");
        assert_eq!(entries(dir.path()), ["out.png"], "{name}");
    }
    // Negative control: a good render does replace it, atomically.
    let o = lucerna(
        &["render", "builtin:cube", "-o", "out.png", "--size", "16x16"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(&std::fs::read(&out).unwrap()[..4], b"\x89PNG");
    assert_eq!(entries(dir.path()), ["out.png"]);
}

#[test]
fn a_missing_mtl_or_texture_renders_with_a_note() {
    for name in [
        "missing-mtl.obj",
        "missing-texture.obj",
        "missing-texture.gltf",
    ] {
        let input = bad(name);
        let dir = tempfile::tempdir().unwrap();
        let o = lucerna(
            &[
                "render",
                input.to_str().unwrap(),
                "-o",
                "out.png",
                "--size",
                "24x16",
            ],
            dir.path(),
        );
        let err = stderr(&o);
        assert!(o.status.success(), "{name}: {err}");
        assert!(
            err.lines()
                .any(|l| l.starts_with("note: ") && l.contains(name)),
            "{name}: {err}"
        );
        assert!(
            !err.lines().any(|l| l.starts_with("error")),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert_eq!(entries(dir.path()), ["out.png"], "{name}");
    }
}

#[test]
fn the_input_is_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("tri.obj");
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(&model, text).unwrap();
    // The same file by another name: a .png symlink to the model.
    #[cfg(unix)]
    std::os::unix::fs::symlink(&model, dir.path().join("alias.png")).unwrap();
    // `render x.png -o x.png`: an image given as input and output.
    std::fs::write(dir.path().join("x.png"), b"not really a png").unwrap();
    let mut cases = vec![("tri.obj", "tri.obj"), ("x.png", "x.png")];
    if cfg!(unix) {
        cases.push(("tri.obj", "alias.png"));
    }
    for (input, output) in cases {
        for command in ["render", "compare"] {
            let o = lucerna(&[command, input, "-o", output], dir.path());
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{command} {input} -o {output}: {err}"
            );
            assert_eq!(
                err.trim_end(),
                format!("error: {output}: refusing to overwrite the input file")
            );
        }
    }
    assert_eq!(std::fs::read_to_string(&model).unwrap(), text);
    assert_eq!(
        std::fs::read(dir.path().join("x.png")).unwrap(),
        b"not really a png"
    );
    let mut expected = vec!["tri.obj", "x.png"];
    if cfg!(unix) {
        expected.insert(0, "alias.png");
    }
    assert_eq!(entries(dir.path()), expected);
}

#[test]
fn absurd_sizes_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna_within(
        &["render", "--size", "100000x10", "-o", "out.png"],
        dir.path(),
        Duration::from_secs(20),
    );
    assert_eq!(o.status.code(), Some(2), "clap usage error");
    let err = stderr(&o);
    assert_eq!(
        err.lines().next().unwrap(),
        "error: invalid value '100000x10' for '--size <WxH>': image size 100000x10 is out of range (1 to 16384 on each side)"
    );
    assert!(!err.contains("panicked"));
    for size in ["0x10", "10x", "axb"] {
        let o = lucerna(&["render", "--size", size, "-o", "out.png"], dir.path());
        assert_eq!(o.status.code(), Some(2), "{size}");
    }
    // In range per side, but 65536² samples with 4× supersampling.
    let o = lucerna_within(
        &[
            "render",
            "builtin:cube",
            "--size",
            "16384x16384",
            "--ssaa",
            "4",
            "-o",
            "out.png",
        ],
        dir.path(),
        Duration::from_secs(20),
    );
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: builtin:cube: supersampled image 65536x65536 exceeds 16384 on a side"
    );
    assert_eq!(entries(dir.path()), Vec::<String>::new());
}

#[test]
fn huge_inputs_are_refused_without_a_hang() {
    // 33 million triangles asked for, a 2^31-element accessor, 300 nested
    // nodes: each refused from its counts, well inside the limit.
    let dir = tempfile::tempdir().unwrap();
    for name in ["huge-mesh.toml", "huge-count.gltf", "deep-nodes.gltf"] {
        let input = bad(name);
        let o = lucerna_within(
            &["render", input.to_str().unwrap(), "-o", "out.png"],
            dir.path(),
            Duration::from_secs(20),
        );
        assert_clean_failure(&o, name);
    }
    assert_eq!(entries(dir.path()), Vec::<String>::new());
}

#[test]
fn unwritable_outputs_fail_cleanly_and_leave_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("folder.png")).unwrap();
    for (output, problem) in [
        ("missing/out.png", "No such file or directory"),
        ("folder.png", "Is a directory"),
        ("out.jpg", "unsupported output format (use .png or .exr)"),
    ] {
        let o = lucerna(
            &["render", "builtin:cube", "--size", "16x16", "-o", output],
            dir.path(),
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{output}: {err}");
        assert!(
            err.starts_with(&format!("error: {output}: ")) && err.contains(problem),
            "{output}: {err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert_eq!(entries(dir.path()), ["folder.png"], "{output}");
        assert_eq!(
            std::fs::read_dir(dir.path().join("folder.png"))
                .unwrap()
                .count(),
            0
        );
    }
}

#[test]
fn files_the_input_refers_to_and_the_stats_path_are_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "mtllib tri.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let mtl = "newmtl m\nKd 0.5 0.5 0.5\nmap_Kd tex.png\n";
    std::fs::write(dir.path().join("tri.obj"), obj).unwrap();
    std::fs::write(dir.path().join("tri.mtl"), mtl).unwrap();
    std::fs::write(dir.path().join("tex.png"), b"texture bytes").unwrap();

    // -o onto the texture the material uses.
    let o = lucerna(&["render", "tri.obj", "-o", "tex.png"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("refusing to overwrite") && stderr(&o).contains("tex.png"),
        "{}",
        stderr(&o)
    );
    // --stats onto the input, and --stats equal to -o.
    let o = lucerna(
        &["render", "tri.obj", "-o", "out.png", "--stats", "tri.obj"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = lucerna(
        &["render", "tri.obj", "-o", "out.png", "--stats", "out.png"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: out.png: --stats and -o name the same file"
    );

    assert_eq!(
        std::fs::read(dir.path().join("tex.png")).unwrap(),
        b"texture bytes"
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("tri.obj")).unwrap(),
        obj
    );
    assert_eq!(entries(dir.path()), ["tex.png", "tri.mtl", "tri.obj"]);
}
