//! End to end through the renderer: what this crate loads is lit and in
//! view. (The renderer's own correctness is tested in lucerna-shading; these
//! check the loader's conventions: winding, normal directions, the fitted
//! camera and the default rig.)
//!
//! `LUCERNA_SCENE_PNG=DIR` also writes the images to DIR for a look.

use std::path::{Path, PathBuf};

use lucerna_scene::{LoadedScene, load};
use lucerna_shading::{Method, render};

struct Stats {
    coverage: f64,
    mean: f64,
}

fn render_stats(
    name: &str,
    loaded: &LoadedScene,
    method: Method,
    width: u32,
    height: u32,
) -> Stats {
    let mut options = loaded.options;
    options.width = width;
    options.height = height;
    options.method = method;
    options.ssaa = 1;
    let frame = render(&loaded.scene, &options);
    let background = options.encoding.encode_rgba8(options.background);
    let mut covered = 0usize;
    let mut sum = 0.0f64;
    for p in &frame.pixels {
        if p[..3] != background[..3] {
            covered += 1;
            sum += f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2]);
        }
    }
    if let Some(dir) = std::env::var_os("LUCERNA_SCENE_PNG") {
        let file = PathBuf::from(dir).join(format!("{name}-{method}.png"));
        let bytes: Vec<u8> = frame
            .pixels
            .iter()
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        image::save_buffer(&file, &bytes, width, height, image::ExtendedColorType::Rgb8).unwrap();
    }
    Stats {
        coverage: covered as f64 / frame.pixels.len() as f64,
        mean: if covered == 0 {
            0.0
        } else {
            sum / (3.0 * covered as f64)
        },
    }
}

#[test]
fn the_demo_renders_lit_with_every_method() {
    let demo = lucerna_scene::demo();
    for method in [Method::Flat, Method::Gouraud, Method::Phong] {
        let s = render_stats("demo", &demo, method, 240, 135);
        assert!(s.coverage > 0.5, "{method}: coverage {}", s.coverage);
        assert!((25.0..200.0).contains(&s.mean), "{method}: mean {}", s.mean);
    }
}

#[test]
fn every_shipped_model_alone_is_in_view_and_lit() {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models");
    for relative in [
        "obj-cornell-box/CornellBox-Original.obj",
        "obj-kenney-taxi/taxi.obj",
        "obj-smoothing-groups-cube/issue-162-smoothing-group.obj",
        "obj-cube-mcguire/cube.obj",
        "gltf-Box/glTF/Box.gltf",
        "gltf-node-hierarchy/02_node_hierarchy.gltf",
        "gltf-SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf",
    ] {
        let loaded = load(&models.join(relative)).unwrap();
        let name = relative.split('/').next().unwrap();
        let s = render_stats(name, &loaded, Method::Phong, 96, 72);
        assert!(s.coverage > 0.05, "{relative}: coverage {}", s.coverage);
        assert!(
            s.mean > 20.0,
            "{relative}: mean {} (unlit or facing away?)",
            s.mean
        );
    }
}
