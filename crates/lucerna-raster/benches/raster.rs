//! Raster core throughput at 1920×1080: depth only, a trivial fragment
//! stage (constant colour) and deferred (visibility + resolve), on 1 and 2
//! threads. Deterministic scenes; see the crate README for results.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use lucerna_raster::{Buffer2d, Fragment, RasterConfig, Rasterizer, Visible};

#[path = "support/scenes.rs"]
mod scenes;
use scenes::*;

fn bench(c: &mut Criterion) {
    let scenes = [
        grid("grid_1m_2px", 1000, 500),
        sphere("sphere_1m", 1000, 501),
        sphere("sphere_80k", 200, 201),
        sphere("sphere_528", 24, 12),
        large("large_500", 500),
        fullscreen("fullscreen_8", 8),
    ];
    let raster = Rasterizer::new(RasterConfig::default());
    for scene in &scenes {
        let vertices = scene.vertices();
        let mut depth = Buffer2d::new(WIDTH, HEIGHT, 1.0f32);
        let mut colour = Buffer2d::new(WIDTH, HEIGHT, 0u32);
        let shaded = raster.draw(
            &vertices,
            &scene.triangles,
            &|_: &Fragment<()>| Some(0xff80_4020u32),
            0,
            &mut colour,
        );
        let resolved = raster.draw_deferred(
            &scene.positions,
            &scene.triangles,
            &|_, _, v: &Visible| v.triangle,
            0,
            &mut colour,
        );
        println!(
            "scene {}: {} triangles, {} culled, {} fragments shaded (forward), {} pixels resolved (deferred)",
            scene.name,
            scene.triangles.len(),
            shaded.triangles_culled,
            shaded.fragments_shaded,
            resolved.fragments_shaded
        );
        let mut group = c.benchmark_group(scene.name);
        group.throughput(Throughput::Elements(scene.triangles.len() as u64));
        group.sample_size(10);
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            group.bench_function(BenchmarkId::new("depth", threads), |b| {
                b.iter(|| {
                    pool.install(|| {
                        raster.draw_depth(&scene.positions, &scene.triangles, &mut depth)
                    })
                })
            });
            group.bench_function(BenchmarkId::new("flat_colour", threads), |b| {
                let shader = |_: &Fragment<()>| Some(0xff80_4020u32);
                b.iter(|| {
                    pool.install(|| {
                        raster.draw(&vertices, &scene.triangles, &shader, 0, &mut colour)
                    })
                })
            });
            group.bench_function(BenchmarkId::new("deferred", threads), |b| {
                let resolve = |_, _, v: &Visible| v.triangle;
                b.iter(|| {
                    pool.install(|| {
                        raster.draw_deferred(
                            &scene.positions,
                            &scene.triangles,
                            &resolve,
                            0,
                            &mut colour,
                        )
                    })
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
