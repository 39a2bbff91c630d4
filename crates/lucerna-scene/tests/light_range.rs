//! Light `range` (KHR_lights_punctual, and `range = R` on a TOML light):
//! the extension's window `clamp(1 − (d/range)⁴, 0, 1)` on top of the
//! distance attenuation, so that a point at or beyond the range gets only
//! the ambient term. Self-contained (writes its own files), so it also runs
//! from the published package.

use std::path::{Path, PathBuf};

use glam::Vec3;
use lucerna_reflection::{Attenuation, Light, LightKind, Material, Specular, shade};
use lucerna_scene::{LoadedScene, load, load_toml_str};

/// A folder of its own under the system temporary folder, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("lucerna-range-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn toml_scene(light: &str) -> Result<LoadedScene, lucerna_scene::SceneError> {
    let source = format!(
        "[camera]\neye = [0, 3, 3]\n[[object]]\nmodel = \"builtin:plane\"\n\n[[light]]\n{light}\n"
    );
    load_toml_str(&source, Path::new("range.toml"))
}

fn range_of(light: &Light) -> Option<f32> {
    match *light.kind() {
        LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
            attenuation.range()
        }
        LightKind::Directional { .. } => None,
    }
}

/// The colour `light` gives a surface point facing +y at `point`, seen
/// from above.
fn lit(light: &Light, point: Vec3) -> Vec3 {
    let material = Material::default();
    shade(
        &material,
        std::slice::from_ref(light),
        Specular::Reflect,
        point,
        Vec3::Y,
        point + Vec3::new(0.0, 2.0, 0.5),
    )
}

#[test]
fn a_toml_light_with_a_range_leaves_points_beyond_it_with_ambient_only() {
    let loaded = toml_scene("position = [0, 1, 0]\nambient = [0.1, 0.1, 0.1]\nrange = 2").unwrap();
    let light = loaded.scene.lights[0];
    assert_eq!(range_of(&light), Some(2.0));
    // The same light without a range: the ambient-only colour is what the
    // ranged light gives beyond its range.
    let ambient_only = Light::new(
        LightKind::Point {
            position: Vec3::new(0.0, 1.0, 0.0),
            attenuation: Attenuation::NONE,
        },
        Vec3::splat(0.1),
        Vec3::ZERO,
        Vec3::ZERO,
    )
    .unwrap();
    let unbounded = toml_scene("position = [0, 1, 0]\nambient = [0.1, 0.1, 0.1]")
        .unwrap()
        .scene
        .lights[0];
    assert_eq!(range_of(&unbounded), None);
    for x in [1.8f32, 2.5, 10.0] {
        // Distance from the light sqrt(1 + x²) > 2 for x > sqrt(3).
        let point = Vec3::new(x, 0.0, 0.0);
        assert_eq!(lit(&light, point), lit(&ambient_only, point), "x = {x}");
        assert!(
            lit(&unbounded, point).x > lit(&ambient_only, point).x,
            "without a range, x = {x} is lit"
        );
    }
    // Inside the range the point is lit, a little less than without it.
    let near = Vec3::new(0.5, 0.0, 0.0);
    assert!(lit(&light, near).x > lit(&ambient_only, near).x);
    assert!(lit(&light, near).x < lit(&unbounded, near).x);
}

#[test]
fn a_ranged_light_darkens_the_far_part_of_a_rendered_plane() {
    let render = |light: &str| {
        let loaded = toml_scene(light).unwrap();
        lucerna_shading::render(
            &loaded.scene,
            &lucerna_shading::RenderOptions {
                width: 64,
                height: 48,
                ..loaded.options
            },
        )
        .pixels
    };
    let ranged = render("position = [0, 0.3, 0]\nambient = [0.1, 0.1, 0.1]\nrange = 1");
    let unbounded = render("position = [0, 0.3, 0]\nambient = [0.1, 0.1, 0.1]");
    let ambient = render("position = [0, 0.3, 0]\nambient = [0.1, 0.1, 0.1]\ndiffuse = [0, 0, 0]");
    // The plane's near corner (bottom left of the image) is beyond the
    // range: exactly the ambient-only colour there, lit without a range.
    let corner = 47 * 64 + 1;
    assert_eq!(ranged[corner], ambient[corner]);
    assert_ne!(unbounded[corner], ambient[corner]);
    // Under the light, the ranged light still lights the plane.
    let centre = 24 * 64 + 32;
    assert_ne!(ranged[centre], ambient[centre]);
}

#[test]
fn a_bad_toml_range_names_the_key_line_and_file() {
    for (value, column) in [("0", 9), ("-1", 9), ("nan", 9), ("inf", 9), ("-0.0", 9)] {
        let e = toml_scene(&format!("position = [0, 1, 0]\nrange = {value}"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("range.toml:8:{column}: ")) && e.contains("range"),
            "{value}: {e}"
        );
    }
    let e = toml_scene("type = \"directional\"\nrange = 3")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("range.toml:8:9: ") && e.contains("directional"),
        "{e}"
    );
}

/// A glTF file: one triangle and a point light with `light` as its JSON
/// (at (0, 0, 1)), written into `dir`.
fn gltf_with_light(dir: &Path, light: &str) -> PathBuf {
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{light}]}}}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 1]}}],
  "nodes": [
    {{"mesh": 0}},
    {{"name": "Lamp", "translation": [0, 0, 1], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}
  ],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
  "buffers": [{{"byteLength": 36,
    "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}}]
}}"#
    );
    let path = dir.join("lamp.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn a_gltf_light_range_becomes_the_window_and_scales_with_fit() {
    let dir = TempDir::new("gltf");
    let path = gltf_with_light(
        &dir.0,
        r#"{"type": "point", "intensity": 3.0, "range": 1.5}"#,
    );
    let loaded = load(&path).unwrap();
    assert!(
        loaded.notes.iter().all(|n| !n.contains("range")),
        "no note about the range any more: {:?}",
        loaded.notes
    );
    // A model alone is fitted: the triangle's largest extent 1 becomes 2,
    // so the range doubles with it.
    let light = loaded.scene.lights[0];
    let range = range_of(&light).expect("a range");
    assert!((range - 3.0).abs() < 1e-5, "{range}");
    let LightKind::Point { position, .. } = *light.kind() else {
        panic!("a point light")
    };
    // Beyond the range: nothing but the (zero) ambient term.
    let far = position + Vec3::new(0.0, -3.5, 0.0);
    assert_eq!(lit(&light, far), Vec3::ZERO);
    assert!(lit(&light, position + Vec3::new(0.0, -1.0, 0.0)).x > 0.0);
    // Without a range, no window.
    let path = gltf_with_light(&dir.0, r#"{"type": "point", "intensity": 3.0}"#);
    assert_eq!(range_of(&load(&path).unwrap().scene.lights[0]), None);
}

#[test]
fn a_bad_gltf_range_names_the_file_and_the_light() {
    let dir = TempDir::new("bad");
    for range in ["0", "-2", "1e39"] {
        let path = gltf_with_light(
            &dir.0,
            &format!(r#"{{"type": "spot", "range": {range}, "spot": {{}}}}"#),
        );
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.contains("lamp.gltf") && e.contains("range"),
            "{range}: {e}"
        );
    }
}
