//! `--camera NAME|INDEX` through the binary, against
//! `assets/models/gltf-cameras/cameras.gltf` (excluded from the published
//! package, which has no assets/).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lucerna(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lucerna"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn cameras_gltf() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/models/gltf-cameras/cameras.gltf")
        .display()
        .to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_through_a_named_or_indexed_camera() {
    let dir = tempfile::tempdir().unwrap();
    let model = cameras_gltf();
    let mut images = Vec::new();
    for (camera, out) in [
        ("Side", "side.png"),
        ("1", "one.png"),
        ("Front", "front.png"),
    ] {
        let o = lucerna(
            &[
                "render", &model, "--camera", camera, "--size", "64x48", "-o", out,
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{camera}: {}", stderr(&o));
        images.push(std::fs::read(dir.path().join(out)).unwrap());
    }
    assert_eq!(
        images[0], images[1],
        "name and index select the same camera"
    );
    assert_ne!(images[0], images[2], "another camera, another image");
    // compare takes --camera too.
    let o = lucerna(
        &[
            "compare",
            &model,
            "--camera",
            "Side",
            "--size",
            "32x24",
            "-o",
            "sheet.png",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_unknown_camera_is_one_error_line_listing_the_cameras() {
    let dir = tempfile::tempdir().unwrap();
    let model = cameras_gltf();
    for camera in ["Back", "5", "Top"] {
        let o = lucerna(
            &["render", &model, "--camera", camera, "-o", "out.png"],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(1), "{camera}");
        let err = stderr(&o);
        let error_lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(error_lines.len(), 1, "{err}");
        assert!(error_lines[0].contains("cameras.gltf"), "{err}");
        assert!(
            error_lines[0].contains("'Front'") || error_lines[0].contains("orthographic"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "no output"
        );
    }
    // The built-in demo and OBJ models have no glTF cameras.
    let o = lucerna(&["render", "--camera", "0", "-o", "out.png"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no glTF model"), "{}", stderr(&o));
}

#[test]
fn info_lists_the_cameras_with_their_indices() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(&["info", &cameras_gltf()], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("cameras     2"), "{text}");
    assert!(
        text.contains("0 'Front'") && text.contains("1 'Side'"),
        "{text}"
    );
}
