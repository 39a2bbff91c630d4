//! `draw_depth` in batches of chunks (set up a batch, draw the tiles it
//! touches, carry each tile's depth to the next batch in the target)
//! against the same pass in one batch (every tile visited once, after the
//! whole frame is set up): the same depth bits and draw statistics on
//! random perspective triangles (sub-pixel to several screens, overlapping
//! across batches, near-clipped) and on layered grids of tiny triangles,
//! for every depth test, with and without depth writes, two cull modes,
//! targets that are not a multiple of the tile, and 1 and 2 threads; a
//! pass that clears a tile at every batch's visit instead of loading its
//! depth makes the comparison fail.

use glam::Vec4;

use super::support::{Rng, random_centre, random_vertex};
use crate::setup::CHUNK;
use crate::{Buffer2d, CullMode, DepthTest, DrawStats, RasterConfig, Rasterizer};

/// Random perspective triangles of every size, `count` of them.
fn random(count: usize, rng: &mut Rng) -> (Vec<Vec4>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    for t in 0..count {
        let size = [0.005, 0.02, 0.1, 0.6, 3.0][t % 5];
        let centre = random_centre(rng);
        for _ in 0..3 {
            positions.push(random_vertex(rng, centre, size));
        }
    }
    let triangles = crate::sequential_triangles(positions.len());
    (positions, triangles)
}

/// `layers` grids of `nx × ny` cells over the target, each at its own
/// random tilt in depth, drawn one after the other (so a tile is touched
/// by several batches, and the later layers' depths decide it).
fn layered_grids(nx: u32, ny: u32, layers: u32, rng: &mut Rng) -> (Vec<Vec4>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for _ in 0..layers {
        let base = positions.len() as u32;
        let (z0, zx, zy) = (
            rng.range(-0.5, 0.5) as f32,
            rng.range(-0.4, 0.4) as f32,
            rng.range(-0.4, 0.4) as f32,
        );
        for j in 0..=ny {
            for i in 0..=nx {
                let x = 2.2 * i as f32 / nx as f32 - 1.1 + rng.range(-0.002, 0.002) as f32;
                let y = 2.2 * j as f32 / ny as f32 - 1.1 + rng.range(-0.002, 0.002) as f32;
                positions.push(Vec4::new(x, y, z0 + zx * x + zy * y, 1.0));
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                let a = base + j * (nx + 1) + i;
                triangles.extend([[a, a + 1, a + nx + 2], [a, a + nx + 2, a + nx + 1]]);
            }
        }
    }
    (positions, triangles)
}

/// The depth bits and statistics of one `draw_depth` into a `w × h` target
/// that starts out holding a value no pass writes.
fn depth_bits(
    raster: &Rasterizer,
    positions: &[Vec4],
    triangles: &[[u32; 3]],
    (w, h): (u32, u32),
    threads: usize,
) -> (Vec<u32>, DrawStats) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let mut depth = Buffer2d::new(w, h, 0.123_f32);
    let stats = pool.install(|| raster.draw_depth(positions, triangles, &mut depth));
    (
        depth.as_slice().iter().map(|d| d.to_bits()).collect(),
        stats,
    )
}

/// The configurations compared: every depth test (clear depth 0 for the
/// greater ones, 0.7 for `Always`), with and without depth writes, with and
/// without back-face culling.
fn configs() -> Vec<RasterConfig> {
    [
        (DepthTest::Less, 1.0, true, CullMode::None),
        (DepthTest::LessEqual, 1.0, false, CullMode::Back),
        (DepthTest::Greater, 0.0, true, CullMode::Back),
        (DepthTest::GreaterEqual, 0.0, false, CullMode::None),
        (DepthTest::Always, 0.7, true, CullMode::None),
        (DepthTest::Always, 0.7, false, CullMode::Back),
    ]
    .into_iter()
    .map(
        |(depth_test, clear_depth, depth_write, cull)| RasterConfig {
            depth_test,
            clear_depth,
            depth_write,
            cull,
            ..RasterConfig::default()
        },
    )
    .collect()
}

/// Pixels that differ between batches of `chunks` (broken or not) and one
/// batch, over every configuration, both scenes and 1 and 2 threads; also
/// how many pixels of the one-batch pass differ from the clear depth (so the
/// scenes draw something).
fn differing_pixels(chunks: &[usize], broken: bool) -> (usize, usize) {
    let mut rng = Rng::new(0x5eed_ba7c);
    // Over three chunks of random triangles (four batches of one chunk),
    // and three layers of a 90 × 24 grid (12 960 triangles, four chunks).
    let scenes = [
        (random(3 * CHUNK + 123, &mut rng), (333, 217)),
        (layered_grids(90, 24, 3, &mut rng), (640, 400)),
    ];
    let (mut differ, mut written) = (0, 0);
    for config in configs() {
        let whole = Rasterizer::new(config).with_depth_batches(usize::MAX, false);
        for ((positions, triangles), size) in &scenes {
            let (reference, reference_stats) = depth_bits(&whole, positions, triangles, *size, 1);
            let clear = config.clear_depth.to_bits();
            written += reference.iter().filter(|&&d| d != clear).count();
            for &c in chunks {
                let batched = Rasterizer::new(config).with_depth_batches(c, broken);
                let threads: &[usize] = if c == 1 { &[1, 2] } else { &[2] };
                for &threads in threads {
                    let (bits, stats) = depth_bits(&batched, positions, triangles, *size, threads);
                    assert_eq!(stats, reference_stats);
                    differ += bits.iter().zip(&reference).filter(|(a, b)| a != b).count();
                }
            }
        }
    }
    (differ, written)
}

#[test]
fn batches_give_the_depths_of_one_batch() {
    let (differ, written) = differing_pixels(&[1, 3, crate::rasterizer::DEPTH_BATCH_CHUNKS], false);
    assert!(written > 200_000, "the scenes draw too little: {written}");
    assert_eq!(differ, 0);
}

#[test]
fn a_batch_that_forgets_the_earlier_depths_is_caught() {
    let (differ, _) = differing_pixels(&[1], true);
    assert!(differ > 10_000, "only {differ} pixels differ");
}
