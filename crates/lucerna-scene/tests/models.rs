//! Loading the models and scenes shipped in `assets/`, and what the loaders
//! must get right about them (transforms, sparse accessors, lights, normals).

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use lucerna_reflection::LightKind;
use lucerna_scene::{LoadedScene, inspect, load};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

fn model(relative: &str) -> PathBuf {
    assets().join("models").join(relative)
}

fn files_with(dir: &Path, extensions: &[&str], out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files_with(&path, extensions, out);
        } else if path.extension().is_some_and(|e| {
            extensions.contains(&e.to_string_lossy().to_ascii_lowercase().as_str())
        }) {
            out.push(path);
        }
    }
}

fn check_render_ready(path: &Path, loaded: &LoadedScene) {
    assert!(!loaded.scene.objects.is_empty(), "{}", path.display());
    assert!(!loaded.scene.lights.is_empty(), "{}", path.display());
    let camera = loaded.scene.camera.expect("a camera");
    assert!(camera.eye.is_finite() && camera.near > 0.0 && camera.far > camera.near);
    for object in &loaded.scene.objects {
        let normals = object.mesh.normals().unwrap_or_else(|| {
            panic!(
                "{}: object '{}' has no normals",
                path.display(),
                object.name
            )
        });
        assert_eq!(normals.len(), object.mesh.vertex_count());
        assert!(normals.iter().all(|n| n.is_finite()));
        assert!(object.world_from_object.is_finite());
    }
    assert_eq!(loaded.stats.triangles, loaded.scene.triangle_count());
    assert_eq!(loaded.stats.objects, loaded.scene.objects.len());
}

#[test]
fn every_shipped_model_loads_and_is_inspected() {
    let mut files = Vec::new();
    files_with(
        &assets().join("models"),
        &["obj", "gltf", "glb"],
        &mut files,
    );
    assert!(files.len() >= 15, "found only {} models", files.len());
    for path in files {
        let loaded = load(&path).unwrap_or_else(|e| panic!("{e}"));
        check_render_ready(&path, &loaded);
        let info = inspect(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(info.triangles, loaded.stats.triangles, "{}", path.display());
        assert_eq!(info.objects.len(), loaded.scene.objects.len());
    }
}

#[test]
fn every_shipped_scene_loads() {
    let mut files = Vec::new();
    files_with(&assets().join("scenes"), &["toml"], &mut files);
    for path in files {
        let loaded = load(&path).unwrap_or_else(|e| panic!("{e}"));
        check_render_ready(&path, &loaded);
    }
}

#[test]
fn the_demo_scene_loads() {
    let demo = lucerna_scene::demo();
    assert!(demo.scene.objects.len() >= 3);
    assert!(demo.scene.lights.len() >= 2);
    assert!(demo.notes.is_empty(), "{:?}", demo.notes);
    check_render_ready(Path::new("demo"), &demo);
}

#[test]
fn a_model_alone_is_fitted_and_gets_a_camera_and_the_rig() {
    let path = model("obj-cornell-box/CornellBox-Original.obj");
    let loaded = load(&path).unwrap();
    let bounds = loaded.scene.bounds().unwrap();
    let (min, max) = bounds;
    let center = 0.5 * (min + max);
    assert!(center.length() < 1.0e-5, "centre {center}");
    assert!(((max - min).max_element() - 2.0).abs() < 1.0e-5);
    let camera = loaded.scene.camera.unwrap();
    let aspect = loaded.options.width as f32 / loaded.options.height as f32;
    let fitted = lucerna_shading::Camera::fit(lucerna_mesh::Aabb { min, max }, aspect);
    assert_eq!(camera, fitted);
    assert_eq!(loaded.scene.lights, lucerna_scene::default_lights(&camera));
    assert_eq!(loaded.scene.lights.len(), 3);
}

#[test]
fn gltf_instancing_puts_the_second_instance_at_plus_one_x() {
    for layout in ["glTF/SimpleMeshes.gltf", "glTF-Embedded/SimpleMeshes.gltf"] {
        let info = inspect(&model(&format!("gltf-SimpleMeshes/{layout}"))).unwrap();
        assert_eq!(info.objects.len(), 2);
        assert_eq!(info.triangles, 2);
        // Without fit: the scene file with the model as it is.
        let scene = format!(
            "[[object]]\nmodel = \"{}\"\n",
            model(&format!("gltf-SimpleMeshes/{layout}")).display()
        );
        let loaded = lucerna_scene::load_toml_str(&scene, Path::new("t.toml")).unwrap();
        let [a, b] = &loaded.scene.objects[..] else {
            panic!("two objects expected")
        };
        assert_eq!(a.world_from_object, Mat4::IDENTITY);
        assert_eq!(b.world_from_object, Mat4::from_translation(Vec3::X));
        assert_eq!(a.mesh, b.mesh);
    }
}

#[test]
fn gltf_hierarchy_composes_parent_and_child() {
    let path = model("gltf-node-hierarchy/02_node_hierarchy.gltf");
    let scene = format!("[[object]]\nmodel = \"{}\"\n", path.display());
    let loaded = lucerna_scene::load_toml_str(&scene, Path::new("t.toml")).unwrap();
    let sphere = loaded
        .scene
        .objects
        .iter()
        .find(|o| o.name == "Flat_Sphere")
        .expect("the child node");
    let origin = sphere.world_from_object.transform_point3(Vec3::ZERO);
    assert!(
        (origin - Vec3::new(4.0, 4.0, 0.0)).length() < 1.0e-6,
        "{origin}"
    );
    let cube = loaded
        .scene
        .objects
        .iter()
        .find(|o| o.name == "Cube")
        .unwrap();
    assert_eq!(cube.world_from_object, Mat4::IDENTITY);
}

#[test]
fn gltf_sparse_accessor_replaces_positions_and_normals_are_generated() {
    for layout in ["glTF", "glTF-Embedded"] {
        let path = model(&format!(
            "gltf-SimpleSparseAccessor/{layout}/SimpleSparseAccessor.gltf"
        ));
        let info = inspect(&path).unwrap();
        assert_eq!(info.objects_with_normals, 0);
        let bounds = info.bounds.unwrap();
        // The accessor's declared min/max hold only with the sparse values.
        assert_eq!(bounds.min, Vec3::ZERO);
        assert_eq!(bounds.max, Vec3::new(6.0, 4.0, 0.0));
        let loaded = load(&path).unwrap();
        for n in loaded.scene.objects[0].mesh.normals().unwrap() {
            assert!((n.z.abs() - 1.0).abs() < 1.0e-5, "normal {n} is not ±z");
        }
    }
}

#[test]
fn gltf_box_layouts_agree() {
    let separate = inspect(&model("gltf-Box/glTF/Box.gltf")).unwrap();
    for other in [
        "gltf-Box/glTF-Binary/Box.glb",
        "gltf-Box/glTF-Embedded/Box.gltf",
    ] {
        let info = inspect(&model(other)).unwrap();
        assert_eq!(info.triangles, 12);
        assert_eq!(info.bounds, separate.bounds);
        assert_eq!(info.materials, separate.materials);
    }
    // The root node's matrix turns Z-up into Y-up: the box is 1 × 1 × 1.
    let b = separate.bounds.unwrap();
    assert!((b.max - b.min - Vec3::ONE).abs().max_element() < 1.0e-6);
    let interleaved = inspect(&model("gltf-BoxInterleaved/glTF/BoxInterleaved.gltf")).unwrap();
    assert_eq!(interleaved.triangles, 12);
    assert_eq!(interleaved.objects_with_normals, 1);
}

#[test]
fn gltf_triangles_with_and_without_indices() {
    for path in [
        "gltf-Triangle/glTF/Triangle.gltf",
        "gltf-Triangle/glTF-Embedded/Triangle.gltf",
        "gltf-TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf",
        "gltf-TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
    ] {
        let info = inspect(&model(path)).unwrap();
        assert_eq!((info.triangles, info.vertices), (1, 3), "{path}");
        assert_eq!(info.objects_with_normals, 0);
        let loaded = load(&model(path)).unwrap();
        let normals = loaded.scene.objects[0].mesh.normals().unwrap();
        assert!(normals.iter().all(|n| (*n - Vec3::Z).length() < 1.0e-6));
    }
}

#[test]
fn khr_lights_punctual_one_directional_three_spots() {
    let path = model("gltf-lights-AnimateAllTheThings/AnimateAllTheThings-static.gltf");
    let info = inspect(&path).unwrap();
    let kinds: Vec<&str> = info
        .lights
        .iter()
        .map(|l| match l.light.kind() {
            LightKind::Directional { .. } => "directional",
            LightKind::Point { .. } => "point",
            LightKind::Spot { .. } => "spot",
        })
        .collect();
    let mut sorted = kinds.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, ["directional", "spot", "spot", "spot"]);
    let directional = info
        .lights
        .iter()
        .find(|l| l.name == "KHR_lights_punctual-dir")
        .unwrap();
    // intensity π, colour white: Ld = Ls = 1.
    assert!(
        (directional.light.diffuse() - Vec3::ONE)
            .abs()
            .max_element()
            < 1.0e-6
    );
    let red = info
        .lights
        .iter()
        .find(|l| l.name == "KHR_lights_punctual-spot2")
        .unwrap();
    match red.light.kind() {
        LightKind::Spot {
            inner_angle,
            outer_angle,
            ..
        } => {
            assert!((inner_angle - 0.195_476_88).abs() < 1.0e-6);
            assert!((outer_angle - 0.244_346_1).abs() < 1.0e-6);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(red.light.diffuse().y, 0.0);
    assert!(
        info.cameras.len() >= 3,
        "perspective cameras: {}",
        info.cameras.len()
    );
    assert!(info.notes.iter().any(|n| n.contains("bind pose")));
    assert!(info.notes.iter().any(|n| n.contains("orthographic")));
    assert!(info.notes.iter().any(|n| n.contains("textures ignored")));
    // A model alone with lights uses them rather than the rig.
    let loaded = load(&path).unwrap();
    assert_eq!(loaded.scene.lights.len(), 4);
}

#[test]
fn obj_negative_indices_crlf_and_mtl_materials() {
    let path = model("obj-cornell-box/CornellBox-Original.obj");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("\r\n") && text.contains(" -1"),
        "the fixture must be CRLF with relative indices"
    );
    let info = inspect(&path).unwrap();
    assert_eq!(info.triangles, 36);
    assert_eq!(info.objects_with_normals, 0);
    let light = info.materials.iter().find(|m| m.name == "light").unwrap();
    assert_eq!(light.material.emission(), Vec3::new(17.0, 12.0, 4.0));
    let left = info
        .materials
        .iter()
        .find(|m| m.name == "leftWall")
        .unwrap();
    assert_eq!(left.material.kd(), Vec3::new(0.63, 0.065, 0.05));
    assert!(info.notes.is_empty(), "{:?}", info.notes);
}

#[test]
fn obj_materials_without_ka_ks_get_the_defaults() {
    let info = inspect(&model("obj-kenney-taxi/taxi.obj")).unwrap();
    assert_eq!(info.triangles, 1816);
    let defaults = lucerna_reflection::Material::default();
    for m in &info.materials {
        assert_eq!(m.material.ks(), defaults.ks(), "{}", m.name);
        assert_eq!(m.material.shininess(), defaults.shininess(), "{}", m.name);
    }
    assert!(info.welded.degenerate_triangles >= 6);
}

fn crease_scene(crease: f32) -> LoadedScene {
    let path = model("obj-smoothing-groups-cube/issue-162-smoothing-group.obj");
    let scene = format!(
        "[normals]\nsource = \"computed\"\ncrease = {crease}\n[[object]]\nmodel = \"{}\"\n",
        path.display()
    );
    lucerna_scene::load_toml_str(&scene, Path::new("t.toml")).unwrap()
}

/// Largest angle (degrees) between a vertex normal and the face normal of
/// a triangle that uses it, over the whole scene.
fn worst_normal_deviation(loaded: &LoadedScene) -> f32 {
    let mut worst: f32 = 0.0;
    for object in &loaded.scene.objects {
        let normals = object.mesh.normals().unwrap();
        for (face, tri) in object.mesh.face_normals().iter().zip(object.mesh.indices()) {
            for &i in tri {
                let cos = face.dot(normals[i as usize]).clamp(-1.0, 1.0);
                worst = worst.max(cos.acos().to_degrees());
            }
        }
    }
    worst
}

#[test]
fn smoothing_group_cube_keeps_its_creases_below_90_degrees() {
    let hard = crease_scene(60.0);
    assert!(
        worst_normal_deviation(&hard) < 1.0e-3,
        "{}",
        worst_normal_deviation(&hard)
    );
    // Negative control: smoothing across every edge rounds the corners off.
    let smooth = crease_scene(180.0);
    assert!(worst_normal_deviation(&smooth) > 30.0);
}

#[test]
fn missing_mtl_is_a_note_not_an_error() {
    let dir = std::env::temp_dir().join(format!("lucerna-scene-mtl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("tri.obj");
    std::fs::write(
        &obj,
        "mtllib nowhere.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let loaded = load(&obj).unwrap();
    assert_eq!(loaded.scene.objects.len(), 1);
    assert_eq!(
        loaded.scene.objects[0].material,
        lucerna_reflection::Material::default()
    );
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("nowhere.mtl") && n.contains("default materials")),
        "{:?}",
        loaded.notes
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scene_transforms_compose_translate_rotate_scale() {
    let scene = "[[object]]\nmodel = \"builtin:cube\"\ntranslate = [1, 2, 3]\nrotate = [0, 90, 0]\nscale = 2\n";
    let loaded = lucerna_scene::load_toml_str(scene, Path::new("t.toml")).unwrap();
    let m = loaded.scene.objects[0].world_from_object;
    // +x scaled by 2, turned 90° about y (to -z), then moved.
    let p = m.transform_point3(Vec3::X);
    assert!((p - Vec3::new(1.0, 2.0, 1.0)).length() < 1.0e-5, "{p}");
}

#[test]
fn scene_lights_stay_in_world_space_when_objects_are_fitted() {
    let dir = std::env::temp_dir().join(format!("lucerna-scene-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("big.obj");
    std::fs::write(&obj, "v 0 0 0\nv 10 0 0\nv 0 10 0\nf 1 2 3\n").unwrap();
    let scene = format!(
        "[[object]]\nmodel = \"{}\"\nfit = true\n[[light]]\nposition = [0, 0, 1]\nattenuation = [1, 0, 1]\n",
        obj.display()
    );
    let loaded = lucerna_scene::load_toml_str(&scene, Path::new("t.toml")).unwrap();
    // Scene lights are world-space: not moved by the object's fit.
    match loaded.scene.lights[0].kind() {
        LightKind::Point {
            position,
            attenuation,
        } => {
            assert_eq!(*position, Vec3::Z);
            assert_eq!(attenuation.quadratic(), 1.0);
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn weld_false_keeps_the_files_connectivity() {
    // Two triangles folded at 90° along x, sharing the edge by position
    // only (separate vertex indices).
    let dir = std::env::temp_dir().join(format!("lucerna-scene-weld-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("fold.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\nf 5 4 6\n",
    )
    .unwrap();
    let scene = |weld: bool| {
        let text = format!(
            "[normals]\nweld = {weld}\n[[object]]\nmodel = \"{}\"\n",
            obj.display()
        );
        lucerna_scene::load_toml_str(&text, Path::new("t.toml")).unwrap()
    };
    assert!(worst_normal_deviation(&scene(false)) < 1.0e-3);
    // Welded, the shared edge is smoothed (crease 180): 45° off each face.
    assert!((worst_normal_deviation(&scene(true)) - 45.0).abs() < 1.0e-2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn obj_lists_its_material_library_and_textures() {
    let files = lucerna_scene::referenced_files(&model("obj-cube-mcguire/cube.obj"));
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["cube.obj", "default.mtl", "default.png"]);
}

#[test]
fn gltf_lists_external_buffers_but_not_data_uris() {
    let separate = lucerna_scene::referenced_files(&model("gltf-Box/glTF/Box.gltf"));
    assert_eq!(separate.len(), 2, "{separate:?}");
    assert!(separate[1].ends_with("Box0.bin"));
    let embedded = lucerna_scene::referenced_files(&model("gltf-Box/glTF-Embedded/Box.gltf"));
    assert_eq!(embedded.len(), 1, "{embedded:?}");
}
