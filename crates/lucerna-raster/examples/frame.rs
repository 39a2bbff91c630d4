//! Renders one benchmark scene N times (for `perf stat` / `perf record`,
//! which count CPU time and so stay meaningful on a loaded machine):
//! `cargo run --release -p lucerna-raster --example frame -- SCENE MODE THREADS FRAMES`
//! with SCENE in grid_1m_2px, sphere_1m, sphere_80k, sphere_528, large_500,
//! fullscreen_8 and MODE in depth, flat_colour, deferred.

use lucerna_raster::{Buffer2d, Fragment, RasterConfig, Rasterizer, Visible};

#[path = "../benches/support/scenes.rs"]
mod scenes;
use scenes::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.to_string());
    let scene = match arg(1, "grid_1m_2px").as_str() {
        "sphere_1m" => sphere("sphere_1m", 1000, 501),
        "sphere_80k" => sphere("sphere_80k", 200, 201),
        "sphere_528" => sphere("sphere_528", 24, 12),
        "large_500" => large("large_500", 500),
        "fullscreen_8" => fullscreen("fullscreen_8", 8),
        _ => grid("grid_1m_2px", 1000, 500),
    };
    let mode = arg(2, "depth");
    let threads: usize = arg(3, "1").parse().unwrap_or(1);
    let frames: usize = arg(4, "20").parse().unwrap_or(20);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let raster = Rasterizer::new(RasterConfig::default());
    let vertices = scene.vertices();
    let mut depth = Buffer2d::new(WIDTH, HEIGHT, 1.0f32);
    let mut colour = Buffer2d::new(WIDTH, HEIGHT, 0u32);
    let mut times = Vec::with_capacity(frames);
    for _ in 0..frames {
        let start = std::time::Instant::now();
        pool.install(|| match mode.as_str() {
            "flat_colour" => {
                raster.draw(
                    &vertices,
                    &scene.triangles,
                    &|_: &Fragment<()>| Some(0xff80_4020u32),
                    0,
                    &mut colour,
                );
            }
            "deferred" => {
                raster.draw_deferred(
                    &scene.positions,
                    &scene.triangles,
                    &|_, _, v: &Visible| v.triangle,
                    0,
                    &mut colour,
                );
            }
            _ => {
                raster.draw_depth(&scene.positions, &scene.triangles, &mut depth);
            }
        });
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    // The minimum is the most robust number on a loaded machine.
    println!(
        "{} {} threads={} wall ms/frame: min {:.2} median {:.2}",
        scene.name,
        mode,
        threads,
        times.first().copied().unwrap_or(0.0),
        times.get(times.len() / 2).copied().unwrap_or(0.0)
    );
}
