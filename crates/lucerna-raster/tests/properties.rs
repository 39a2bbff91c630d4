//! proptest properties with a fixed seed: interpolation invariants and
//! thread-count independence.

use glam::{Vec2, Vec3, Vec4};
use lucerna_raster::{
    Buffer2d, ClipVertex, Fragment, Interpolation, RasterConfig, Rasterizer, Visible,
    sequential_triangles,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &[0x5e; 32]),
    )
}

/// A clip-space vertex from NDC x, y, a depth in (-1, 1) and w in [0.2, 5].
fn vertex() -> impl Strategy<Value = Vec4> {
    (-1.5f32..1.5, -1.5f32..1.5, -0.9f32..0.9, 0.2f32..5.0)
        .prop_map(|(x, y, z, w)| Vec4::new(x * w, y * w, z * w, w))
}

#[test]
fn barycentrics_sum_to_one_and_are_non_negative() {
    runner(48)
        .run(&proptest::collection::vec(vertex(), 3..=30), |positions| {
            let triangles = sequential_triangles(positions.len());
            let vis =
                Rasterizer::new(RasterConfig::default()).visibility(&positions, &triangles, 48, 48);
            for v in vis.as_slice().iter().flatten() {
                let b = v.barycentric;
                prop_assert!(
                    (b.element_sum() - 1.0).abs() <= 2e-6,
                    "sum {}",
                    b.element_sum()
                );
                prop_assert!(
                    b.min_element() >= -1e-6 && b.max_element() <= 1.0 + 1e-6,
                    "{b}"
                );
                prop_assert!((0.0..=1.0).contains(&v.depth));
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn at_a_vertex_the_attribute_equals_the_vertex_value() {
    // A closed fan of 4..8 triangles around a vertex exactly on the centre of
    // pixel (cx, cy): by the fill rule exactly one of them covers that
    // sample, and there the attribute must be the shared vertex's value.
    let strategy = (
        4usize..20,
        4usize..20,
        proptest::collection::vec((0.5f32..1.5, 0.2f32..4.0), 4..8),
        0.2f32..4.0,
        (-10.0f32..10.0, -10.0f32..10.0),
        0.0f32..1.0,
    );
    runner(64)
        .run(&strategy, |(cx, cy, ring, centre_w, (ax, ay), phase)| {
            let size = 24u32;
            let ndc = |x: f32, y: f32| {
                Vec2::new(2.0 * x / size as f32 - 1.0, 1.0 - 2.0 * y / size as f32)
            };
            let centre = ndc(cx as f32 + 0.5, cy as f32 + 0.5);
            let mut vertices = vec![ClipVertex {
                position: Vec4::new(centre.x * centre_w, centre.y * centre_w, 0.0, centre_w),
                varying: Vec2::new(ax, ay),
            }];
            let n = ring.len();
            for (k, &(radius, w)) in ring.iter().enumerate() {
                let angle = std::f32::consts::TAU * (k as f32 + phase) / n as f32;
                let p = centre + radius * 0.3 * Vec2::new(angle.cos(), angle.sin());
                vertices.push(ClipVertex {
                    position: Vec4::new(p.x * w, p.y * w, 0.0, w),
                    varying: Vec2::splat(k as f32 * 7.0 - 20.0),
                });
            }
            let triangles: Vec<[u32; 3]> = (0..n as u32)
                .map(|k| [0, k + 1, (k + 1) % n as u32 + 1])
                .collect();
            for interpolation in [Interpolation::Perspective, Interpolation::NoPerspective] {
                let raster = Rasterizer::new(RasterConfig {
                    interpolation,
                    ..RasterConfig::default()
                });
                let mut image = Buffer2d::new(size, size, None);
                let hits = std::sync::atomic::AtomicU32::new(0);
                let shader = |f: &Fragment<Vec2>| {
                    if (f.x, f.y) == (cx as u32, cy as u32) {
                        hits.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    }
                    Some(Some(f.varying))
                };
                raster.draw(&vertices, &triangles, &shader, None, &mut image);
                prop_assert_eq!(hits.into_inner(), 1);
                let got = image.get(cx as u32, cy as u32).unwrap();
                let want = Vec2::new(ax, ay);
                prop_assert!(
                    (got - want).abs().max_element() <= 1e-6 * want.abs().max_element().max(1.0),
                    "{got} vs {want}"
                );
            }
            Ok(())
        })
        .unwrap();
}

/// Renders a scene (forward with a Vec3 varying, and deferred) on a local
/// pool of `threads` threads.
fn render_on(
    threads: usize,
    positions: &[Vec4],
    size: u32,
) -> (Buffer2d<Vec3>, Buffer2d<(u32, Vec3)>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let triangles = sequential_triangles(positions.len());
        let vertices: Vec<_> = positions
            .iter()
            .enumerate()
            .map(|(i, &position)| ClipVertex {
                position,
                varying: Vec3::new(i as f32, (i % 3) as f32, 1.0),
            })
            .collect();
        let raster = Rasterizer::new(RasterConfig::default());
        let mut forward = Buffer2d::new(size, size, Vec3::ZERO);
        raster.draw(
            &vertices,
            &triangles,
            &|f: &Fragment<Vec3>| Some(f.varying * f.depth),
            Vec3::ZERO,
            &mut forward,
        );
        let mut deferred = Buffer2d::new(size, size, (u32::MAX, Vec3::ZERO));
        let resolve = |_, _, v: &Visible| (v.triangle, v.barycentric * v.depth);
        raster.draw_deferred(
            positions,
            &triangles,
            &resolve,
            (u32::MAX, Vec3::ZERO),
            &mut deferred,
        );
        (forward, deferred)
    })
}

/// A seeded scene: mostly small triangles, a few large ones, some crossing
/// the near plane or the guard band.
fn scene(seed: u64, count: usize) -> Vec<Vec4> {
    let mut state = seed | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut positions = Vec::with_capacity(count * 3);
    for i in 0..count {
        let size = match i % 50 {
            0 => 2.0,
            1 => 80.0,
            _ => 0.02 + 0.05 * next(),
        };
        let (cx, cy, cz) = (next() * 2.4 - 1.2, next() * 2.4 - 1.2, next() * 1.6 - 0.8);
        for _ in 0..3 {
            let w = if i % 97 == 0 {
                next() * 2.0 - 0.5
            } else {
                0.5 + next()
            };
            let p = Vec4::new(
                cx + (next() - 0.5) * size,
                cy + (next() - 0.5) * size,
                cz + (next() - 0.5) * 0.2,
                1.0,
            );
            positions.push(Vec4::new(p.x * w, p.y * w, p.z * w, w));
        }
    }
    positions
}

#[test]
fn output_is_identical_for_1_2_and_4_threads() {
    // Enough triangles for several setup chunks (4096 each) and many tiles.
    runner(3)
        .run(&(any::<u64>(), 9000usize..12000), |(seed, count)| {
            let positions = scene(seed, count);
            let size = 300;
            let one = render_on(1, &positions, size);
            prop_assert!(one.0.as_slice().iter().any(|&c| c != Vec3::ZERO));
            for threads in [2, 4] {
                let other = render_on(threads, &positions, size);
                // Compare bits, not float equality.
                let bits = |b: &Buffer2d<Vec3>| {
                    b.as_slice()
                        .iter()
                        .map(|c| c.to_array().map(f32::to_bits))
                        .collect::<Vec<_>>()
                };
                prop_assert_eq!(bits(&one.0), bits(&other.0), "forward, {} threads", threads);
                prop_assert!(one.1 == other.1, "deferred, {} threads", threads);
            }
            Ok(())
        })
        .unwrap();
}
