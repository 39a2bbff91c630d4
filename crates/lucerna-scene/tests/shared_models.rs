//! Every model in the project's shared model folder loads, render-ready.
//!
//! The folder is not part of the repository, so this test runs only when
//! `LUCERNA_SHARED_MODELS` names it, e.g.
//! `LUCERNA_SHARED_MODELS=../shared/models cargo test -p lucerna-scene --test shared_models`.
//! Without the variable the test has nothing to check and passes.

use std::path::{Path, PathBuf};

/// Triangle counts after triangulation, from the folder's README (OBJ:
/// tobj with `triangulate`; glTF: index count / 3, each mesh drawn once).
const EXPECTED: &[(&str, usize)] = &[
    ("obj-stanford-bunny/bunny.obj", 69_451),
    ("obj-armadillo-50k/armadillo.obj", 50_000),
    ("obj-utah-teapot-mcguire/teapot.obj", 15_704),
    ("obj-suzanne/suzanne.obj", 968),
    ("obj-spot/spot_triangulated.obj", 5_856),
    ("obj-spot/spot_quadrangulated.obj", 5_856),
    ("obj-spot/spot_control_mesh.obj", 372),
    ("obj-cornell-box/CornellBox-Original.obj", 36),
    ("obj-cornell-box-sphere/CornellBox-Sphere.obj", 2_188),
    ("obj-cube-mcguire/cube.obj", 12),
    (
        "obj-smoothing-groups-cube/issue-162-smoothing-group.obj",
        12,
    ),
    ("obj-kenney-taxi/taxi.obj", 1_816),
    ("gltf-Box/glTF/Box.gltf", 12),
    ("gltf-Duck/glTF-Binary/Duck.glb", 4_212),
    ("gltf-Avocado/glTF/Avocado.gltf", 682),
    ("gltf-Suzanne/glTF/Suzanne.gltf", 3_936),
    ("gltf-node-hierarchy/02_node_hierarchy.gltf", 60),
];

fn models(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            models(&path, out);
        } else if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("obj" | "gltf" | "glb")
        ) {
            out.push(path);
        }
    }
}

#[test]
fn every_shared_model_loads() {
    let Some(root) = std::env::var_os("LUCERNA_SHARED_MODELS") else {
        return;
    };
    let root = PathBuf::from(root);
    let mut files = Vec::new();
    models(&root, &mut files);
    assert!(
        files.len() >= 30,
        "only {} models under {}",
        files.len(),
        root.display()
    );
    for path in &files {
        let loaded = lucerna_scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        let info = lucerna_scene::inspect(path).unwrap_or_else(|e| panic!("{e}"));
        assert!(loaded.scene.camera.is_some() && !loaded.scene.lights.is_empty());
        for object in &loaded.scene.objects {
            let normals = object.mesh.normals().expect("normals");
            assert!(normals.iter().all(|n| n.is_finite()), "{}", path.display());
        }
        println!(
            "{:<70} {:>7} tris {:>7} verts {:>3} objects {:>2} lights  load {:>7.1} ms (normals {:>6.1} ms)  {} note(s)",
            path.strip_prefix(&root).unwrap().display(),
            info.triangles,
            loaded.stats.vertices,
            loaded.stats.objects,
            loaded.stats.lights,
            loaded.stats.load_ms,
            loaded.stats.normals_ms,
            loaded.notes.len()
        );
    }
    for (relative, triangles) in EXPECTED {
        let info = lucerna_scene::inspect(&root.join(relative)).unwrap();
        assert_eq!(info.triangles, *triangles, "{relative}");
    }
}
