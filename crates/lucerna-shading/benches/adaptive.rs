//! The adaptive method's cost against Phong and Gouraud: lat-long spheres
//! (N stacks, 2N slices; the anchors' two lights, camera and material) at
//! 512 × 512 in sRGB on one thread, the chart's timing size.
//!
//! `cargo bench -p lucerna-shading --bench adaptive -- --warm-up-time 1 --measurement-time 3`
//!
//! The decision overhead per triangle is (adaptive − Gouraud) / triangles on
//! the finest sphere, where adaptive gives almost every triangle to flat or
//! Gouraud; before the timed runs the bench prints adaptive's triangle shares
//! for each sphere.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use lucerna_mesh::shapes;
use lucerna_shading::bench_scenes::AnchorSphere;
use lucerna_shading::{Encoding, Method, RenderOptions, Scene, render};

/// The anchor low-poly scene with its sphere replaced by an N-stack one.
fn lat_long(n: u32) -> Scene {
    let mut scene = AnchorSphere::LowPoly.scene();
    scene.objects[0].mesh = shapes::uv_sphere(1.0, 2 * n, n);
    scene
}

fn options(method: Method) -> RenderOptions {
    RenderOptions {
        width: 512,
        height: 512,
        method,
        encoding: Encoding::Srgb,
        ..RenderOptions::default()
    }
}

fn adaptive(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    let mut group = c.benchmark_group("adaptive_512_1t");
    group.sample_size(20);
    for n in [8u32, 32, 96, 192] {
        let scene = lat_long(n);
        let frame = render(&scene, &options(Method::Adaptive));
        if let Some([flat, gouraud, phong]) = frame.adaptive_counts {
            eprintln!(
                "N = {n}: {} triangles, adaptive flat {flat} / gouraud {gouraud} / phong {phong}",
                scene.triangle_count()
            );
        }
        for method in [Method::Gouraud, Method::Phong, Method::Adaptive] {
            let id = BenchmarkId::new(method.to_string(), format!("N={n}"));
            let o = options(method);
            group.bench_with_input(id, &o, |b, o| {
                pool.install(|| b.iter(|| render(&scene, o)));
            });
        }
    }
    group.finish();
}

criterion_group!(benches, adaptive);
criterion_main!(benches);
