//! End-to-end tests of the `lucerna` binary.

use std::path::Path;
use std::process::{Command, Output};

fn lucerna(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lucerna"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("output exists");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// A small OBJ: a tetrahedron.
fn write_obj(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("tet.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    path
}

#[test]
fn demo_renders_with_the_default_name() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(&["render", "--size", "96x64"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&dir.path().join("lucerna.png")), (96, 64));
    // Only the image is left in the folder (no temporary files).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn each_method_renders_a_model() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write_obj(dir.path());
    let mut images = Vec::new();
    for method in ["flat", "gouraud", "phong"] {
        let out = dir.path().join(format!("{method}.png"));
        let o = lucerna(
            &[
                "render",
                obj.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--method",
                method,
                "--size",
                "80x60",
                "--ssaa",
                "2",
                "--threads",
                "2",
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        assert_eq!(png_size(&out), (80, 60));
        images.push(std::fs::read(&out).unwrap());
    }
    assert_ne!(images[0], images[2], "flat and Phong differ");
}

#[test]
fn compare_makes_a_sheet_three_panels_wide() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(
        &["compare", "--size", "120x90", "-o", "sheet.png"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h) = png_size(&dir.path().join("sheet.png"));
    assert_eq!(w, 360);
    assert!(h > 90, "label strip above the panels");
}

#[test]
fn info_describes_a_model() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write_obj(dir.path());
    let o = lucerna(&["info", obj.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains('4'), "{text}");
}

#[test]
fn missing_input_is_one_error_line_naming_it_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(&["render", "nope.obj", "-o", "out.png"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.starts_with("error: ") && err.contains("nope.obj"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"));
    assert!(!dir.path().join("out.png").exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn malformed_model_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.obj"), "v 0 0 0\nf 1 2 9\n").unwrap();
    let o = lucerna(&["render", "bad.obj", "-o", "out.png"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.obj"));
    assert!(!dir.path().join("out.png").exists());
}

#[test]
fn bad_sizes_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    for size in ["abc", "0x10", "20000x10", "640"] {
        let o = lucerna(&["render", "--size", size], dir.path());
        assert_eq!(o.status.code(), Some(2), "{size}");
        assert!(stderr(&o).contains(size), "{size}: {}", stderr(&o));
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn refuses_to_overwrite_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write_obj(dir.path());
    let before = std::fs::read(&obj).unwrap();
    // Also through a different spelling of the same path.
    let o = lucerna(
        &["render", obj.to_str().unwrap(), "-o", "./tet.obj"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("overwrite"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&obj).unwrap(), before);
}

#[test]
fn unsupported_output_format_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(&["render", "-o", "out.jpg", "--size", "8x8"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("out.jpg"));
}

#[test]
fn exr_and_16_bit_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(&["render", "-o", "out.exr", "--size", "32x24"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let exr = std::fs::read(dir.path().join("out.exr")).unwrap();
    assert_eq!(&exr[..4], &[0x76, 0x2f, 0x31, 0x01], "EXR magic");
    let o = lucerna(
        &["render", "-o", "deep.png", "--png16", "--size", "32x24"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(dir.path().join("deep.png")).unwrap();
    assert_eq!(png[24], 16, "bit depth 16");
}

#[test]
fn stats_json_has_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(
        &[
            "render",
            "--size",
            "64x48",
            "--frames",
            "3",
            "--threads",
            "2",
            "--stats",
            "stats.json",
            "--method",
            "gouraud",
            "--timings",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("stats.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "frames",
        "threads",
        "triangles",
        "width",
        "height",
        "method",
        "median_ms",
        "min_ms",
        "max_ms",
        "stages_ms",
    ] {
        assert!(json.get(key).is_some(), "missing {key} in {text}");
    }
    assert_eq!(json["frames"], 3);
    assert_eq!(json["threads"], 2);
    assert_eq!(json["width"], 64);
    assert_eq!(json["method"], "gouraud");
    assert!(json["min_ms"].as_f64().unwrap() <= json["median_ms"].as_f64().unwrap());
    assert!(json["median_ms"].as_f64().unwrap() <= json["max_ms"].as_f64().unwrap());
    for stage in ["vertex", "raster", "shade", "resolve", "encode"] {
        assert!(json["stages_ms"].get(stage).is_some(), "{stage}");
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("raster") && stdout.contains("vertex"),
        "{stdout}"
    );
}

#[test]
fn compare_methods_lists_the_panels() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = lucerna(args, dir.path());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    run(&["compare", "--size", "60x40", "-o", "default.png"]);
    run(&[
        "compare",
        "--size",
        "60x40",
        "--methods",
        "flat,gouraud,phong",
        "-o",
        "three.png",
    ]);
    run(&[
        "compare",
        "--size",
        "60x40",
        "--methods",
        "phong,adaptive",
        "-o",
        "two.png",
    ]);
    run(&[
        "compare",
        "--size",
        "60x40",
        "--methods",
        "flat,gouraud,phong,adaptive",
        "-o",
        "four.png",
    ]);
    // The default is exactly the three seed methods.
    assert_eq!(
        std::fs::read(dir.path().join("default.png")).unwrap(),
        std::fs::read(dir.path().join("three.png")).unwrap()
    );
    assert_eq!(png_size(&dir.path().join("two.png")).0, 120);
    assert_eq!(png_size(&dir.path().join("four.png")).0, 240);
    // An unknown method is a usage error naming it, and writes nothing.
    let o = lucerna(
        &["compare", "--methods", "flat,toon", "-o", "bad.png"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("toon"), "{}", stderr(&o));
    assert!(!dir.path().join("bad.png").exists());
}

#[test]
fn an_unwritable_stats_path_fails_before_the_image_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let o = lucerna(
        &[
            "render",
            "builtin:cube",
            "--size",
            "16x16",
            "-o",
            "out.png",
            "--stats",
            "missing/stats.json",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.starts_with("error: missing/stats.json: ") && err.contains("'missing' does not exist"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no image left"
    );
}
