//! [`Rasterizer::draw_deferred_per_primitive`] against the per-pixel
//! deferred draw: the same pixels, for any thread count, with each tile's
//! winners resolved once and nothing but winners resolved.

use std::collections::BTreeSet;
use std::sync::Mutex;

use glam::Vec4;

use super::support::{Rng, random_centre, random_vertex};
use crate::{
    Buffer2d, CullMode, DepthTest, FrontFace, PrimitiveResolve, RasterConfig, Rasterizer, Visible,
    Winner,
};

/// Random triangles in perspective, most of them tiny (a pixel or two, as
/// where the per-primitive draw is used), some medium and large, some
/// through the near plane (clipped pieces of one triangle).
fn scene(seed: u64, count: usize) -> (Vec<Vec4>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let mut positions = Vec::new();
    for t in 0..count {
        let size = [0.003, 0.01, 0.006, 0.1, 0.004, 0.6, 0.008, 3.0][t % 8];
        let centre = random_centre(&mut rng);
        for _ in 0..3 {
            positions.push(random_vertex(&mut rng, centre, size));
        }
    }
    let triangles = crate::sequential_triangles(positions.len());
    (positions, triangles)
}

type Pixel = Option<(u32, bool)>;

fn value(w: &Winner) -> Pixel {
    Some((w.triangle, w.front_facing))
}

fn configs() -> Vec<RasterConfig> {
    [
        (DepthTest::Less, CullMode::None, FrontFace::CounterClockwise),
        (DepthTest::Less, CullMode::Back, FrontFace::Clockwise),
        (
            DepthTest::Always,
            CullMode::Front,
            FrontFace::CounterClockwise,
        ),
        (
            DepthTest::GreaterEqual,
            CullMode::None,
            FrontFace::Clockwise,
        ),
    ]
    .into_iter()
    .map(|(depth_test, cull, front_face)| RasterConfig {
        depth_test,
        cull,
        front_face,
        clear_depth: if depth_test == DepthTest::GreaterEqual {
            0.0
        } else {
            1.0
        },
        ..RasterConfig::default()
    })
    .collect()
}

/// The per-pixel reference: `draw_deferred_x4` with the winner's value.
fn reference(config: RasterConfig, seed: u64) -> (Buffer2d<Pixel>, u64) {
    let (positions, triangles) = scene(seed, 3000);
    let mut target = Buffer2d::new(333, 217, Some((u32::MAX, false)));
    let resolve = |_: u32, _: u32, v: &Visible| Some((v.triangle, v.front_facing));
    let stats = Rasterizer::new(config).draw_deferred_x4(
        &positions,
        &triangles,
        &resolve,
        None,
        &mut target,
    );
    (target, stats.fragments_shaded)
}

fn per_primitive<R: PrimitiveResolve<Pixel>>(
    config: RasterConfig,
    seed: u64,
    resolve: &R,
    threads: usize,
) -> (Buffer2d<Pixel>, u64) {
    let (positions, triangles) = scene(seed, 3000);
    // Garbage in the target: every pixel must be written.
    let mut target = Buffer2d::new(333, 217, Some((u32::MAX, true)));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let stats = pool.install(|| {
        Rasterizer::new(config).draw_deferred_per_primitive(
            &positions,
            &triangles,
            resolve,
            None,
            &mut target,
        )
    });
    (target, stats.fragments_shaded)
}

/// A resolve that records every winner it is handed, and the length of
/// each call's list.
struct Recording {
    winners: Mutex<Vec<Winner>>,
}

impl PrimitiveResolve<Pixel> for Recording {
    fn resolve_primitives(&self, winners: &[Winner], out: &mut [Pixel]) {
        assert_eq!(winners.len(), out.len());
        self.winners.lock().unwrap().extend_from_slice(winners);
        value.resolve_primitives(winners, out);
    }
}

#[test]
fn per_primitive_pixels_are_the_deferred_pixels() {
    for seed in 1..4 {
        for config in configs() {
            let (expected, covered) = reference(config, seed);
            assert!(covered > 20_000, "{covered} covered pixels");
            for threads in [1, 2, 4] {
                let recording = Recording {
                    winners: Mutex::new(Vec::new()),
                };
                let (got, count) = per_primitive(config, seed, &recording, threads);
                assert_eq!(count, covered, "seed {seed} {config:?}");
                let differ = got
                    .as_slice()
                    .iter()
                    .zip(expected.as_slice())
                    .filter(|(a, b)| a != b)
                    .count();
                assert_eq!(differ, 0, "seed {seed} {config:?} {threads} threads");
                // Only winners are resolved: the (triangle, facing) pairs
                // handed over are exactly those the image shows.
                let handed: BTreeSet<(u32, bool)> = recording
                    .winners
                    .into_inner()
                    .unwrap()
                    .iter()
                    .map(|w| (w.triangle, w.front_facing))
                    .collect();
                let shown: BTreeSet<(u32, bool)> =
                    expected.as_slice().iter().flatten().copied().collect();
                assert_eq!(handed, shown, "seed {seed} {config:?}");
            }
        }
    }
}

#[test]
fn a_winner_mix_up_is_caught() {
    // Negative test: each winner given its list neighbour's value.
    struct Neighbour;
    impl PrimitiveResolve<Pixel> for Neighbour {
        fn resolve_primitives(&self, winners: &[Winner], out: &mut [Pixel]) {
            let mut shifted = winners.to_vec();
            shifted.rotate_left(1);
            value.resolve_primitives(&shifted, out);
        }
    }
    let config = RasterConfig::default();
    let (expected, _) = reference(config, 1);
    let (got, _) = per_primitive(config, 1, &Neighbour, 2);
    let differ = got
        .as_slice()
        .iter()
        .zip(expected.as_slice())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ > 1000, "{differ}");
}
