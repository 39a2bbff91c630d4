//! Selecting a glTF file's camera: `[camera] gltf = "NAME" | INDEX` in a
//! scene and `LoadOptions::camera` (the CLI's `--camera`), against
//! `assets/models/gltf-cameras/cameras.gltf` (see its `make.py`).

use std::path::{Path, PathBuf};

use glam::Vec3;
use lucerna_scene::{GltfCamera, LoadOptions, LoadedScene, load_toml_str, load_with};
use lucerna_shading::Camera;

fn cameras_gltf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/gltf-cameras/cameras.gltf")
}

/// A scene in the model's folder (so `model = "cameras.gltf"` resolves).
fn scene(toml: &str) -> Result<LoadedScene, lucerna_scene::SceneError> {
    let origin = cameras_gltf().with_file_name("scene.toml");
    load_toml_str(toml, &origin)
}

fn camera(loaded: &LoadedScene) -> Camera {
    loaded.scene.camera.expect("a camera")
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-5
}

#[test]
fn a_scene_selects_a_camera_by_name_with_its_node_transform() {
    let loaded =
        scene("[camera]\ngltf = \"Front\"\n[[object]]\nmodel = \"cameras.gltf\"\n").unwrap();
    let c = camera(&loaded);
    assert!(close(c.eye, Vec3::new(0.0, 0.0, 5.0)), "{c:?}");
    assert!(close(c.target - c.eye, Vec3::NEG_Z), "{c:?}");
    assert!((c.fov_y_degrees - 0.6f32.to_degrees()).abs() < 1e-4);
    assert!((c.near - 0.1).abs() < 1e-7 && (c.far - 100.0).abs() < 1e-4);

    // "Side" sits on a child node: the parent's translation and its own
    // rotation (+90° about y) compose, so it looks along -x from (5, 1, 0);
    // no zfar: 10⁴ × znear.
    let side = camera(
        &scene("[camera]\ngltf = \"Side\"\n[[object]]\nmodel = \"cameras.gltf\"\n").unwrap(),
    );
    assert!(close(side.eye, Vec3::new(5.0, 1.0, 0.0)), "{side:?}");
    assert!(close(side.target - side.eye, Vec3::NEG_X), "{side:?}");
    assert!(close(side.up, Vec3::Y), "{side:?}");
    assert!((side.fov_y_degrees - 0.8f32.to_degrees()).abs() < 1e-4);
    assert!((side.near - 0.5).abs() < 1e-7 && (side.far - 5.0e3).abs() < 1e-2);
}

#[test]
fn an_index_selects_the_same_camera_as_its_name() {
    let by_index = scene("[camera]\ngltf = 1\n[[object]]\nmodel = \"cameras.gltf\"\n").unwrap();
    let by_name =
        scene("[camera]\ngltf = \"Side\"\n[[object]]\nmodel = \"cameras.gltf\"\n").unwrap();
    assert_eq!(camera(&by_index), camera(&by_name));
}

#[test]
fn the_camera_moves_with_the_object() {
    // fit = true scales the unit cube by 2; translate then moves it.
    let loaded = scene(
        "[camera]\ngltf = \"Front\"\n[[object]]\nmodel = \"cameras.gltf\"\nfit = true\ntranslate = [1, 0, 0]\n",
    )
    .unwrap();
    let c = camera(&loaded);
    assert!(close(c.eye, Vec3::new(1.0, 0.0, 10.0)), "{c:?}");
    assert!((c.near - 0.2).abs() < 1e-6 && (c.far - 200.0).abs() < 1e-3);
    // The field of view stays; the aspect comes from the image, not the
    // file's aspectRatio (1.5): an 800 × 600 image renders.
    assert!((c.fov_y_degrees - 0.6f32.to_degrees()).abs() < 1e-4);
}

#[test]
fn a_model_alone_is_seen_through_the_selected_camera() {
    let fitted = load_with(&cameras_gltf(), &LoadOptions::default()).unwrap();
    let options = LoadOptions {
        camera: Some(GltfCamera::Name("Side".to_owned())),
    };
    let side = load_with(&cameras_gltf(), &options).unwrap();
    assert_ne!(camera(&fitted), camera(&side));
    // A model alone has fit = true: the unit cube is scaled by 2 and the
    // camera with it.
    assert!(close(camera(&side).eye, Vec3::new(10.0, 2.0, 0.0)));
    // The option replaces a scene's own [camera].
    let toml_path =
        std::env::temp_dir().join(format!("lucerna-cameras-{}.toml", std::process::id()));
    std::fs::write(
        &toml_path,
        format!(
            "[camera]\neye = [0, 0, 9]\n[[object]]\nmodel = {:?}\n",
            cameras_gltf().display().to_string()
        ),
    )
    .unwrap();
    let overridden = load_with(&toml_path, &options);
    std::fs::remove_file(&toml_path).unwrap();
    assert!(close(
        camera(&overridden.unwrap()).eye,
        Vec3::new(5.0, 1.0, 0.0)
    ));
}

#[test]
fn a_missing_camera_names_the_file_and_lists_its_cameras() {
    for selector in ["\"Nope\"", "7"] {
        let e = scene(&format!(
            "[camera]\ngltf = {selector}\n[[object]]\nmodel = \"cameras.gltf\"\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("cameras.gltf"), "{e}");
        assert!(
            e.contains("0 'Front', 1 'Side', 2 'Top' (unusable: orthographic"),
            "{e}"
        );
    }
}

#[test]
fn an_orthographic_camera_is_a_clear_error() {
    let e = scene("[camera]\ngltf = \"Top\"\n[[object]]\nmodel = \"cameras.gltf\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("cameras.gltf"), "{e}");
    assert!(
        e.contains("camera 2 'Top' cannot be used: orthographic"),
        "{e}"
    );
}

#[test]
fn gltf_takes_the_whole_view_and_a_valid_value() {
    let e = scene("[camera]\ngltf = 0\nfov_y = 30\n[[object]]\nmodel = \"cameras.gltf\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scene.toml:3:9") && e.contains("'fov_y' cannot be combined"),
        "{e}"
    );
    for bad in ["-1", "\"\"", "1.5", "[0]"] {
        let e = scene(&format!(
            "[camera]\ngltf = {bad}\n[[object]]\nmodel = \"cameras.gltf\"\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("scene.toml:2:8") && e.contains("camera name"),
            "{bad}: {e}"
        );
    }
    // A scene without a glTF model has no cameras to select.
    let e = scene("[camera]\ngltf = 0\n[[object]]\nmodel = \"builtin:cube\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scene.toml:2:8") && e.contains("no glTF model"),
        "{e}"
    );
}

#[test]
fn the_selected_camera_changes_the_image() {
    let render = |selector: &str| {
        let loaded = scene(&format!(
            "[image]\nwidth = 64\nheight = 48\n[camera]\ngltf = {selector}\n[[object]]\nmodel = \"cameras.gltf\"\n"
        ))
        .unwrap();
        lucerna_shading::render(&loaded.scene, &loaded.options).pixels
    };
    let front = render("\"Front\"");
    assert_eq!(front, render("0"));
    assert_ne!(front, render("\"Side\""));
    // The cube is in view of both: some pixels are not the background.
    assert!(front.iter().any(|p| p[..3] != [0, 0, 0]));
}
