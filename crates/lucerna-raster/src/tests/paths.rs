//! The fast paths (8×8 blocks, 8-lane rows with `i32` lane stepping, the
//! four-pixel deferred groups) against the per-sample reference walk: the
//! same fragments with the same bits.

use glam::{Vec3, Vec4};

use super::support::{Rng, random_centre, random_varying, random_vertex};
use crate::raster::EdgeRule;
use crate::{
    Buffer2d, ClipVertex, CullMode, DepthTest, Fragment, FragmentShader, Interpolation,
    RasterConfig, Rasterizer, Visible,
};

/// Random triangles in perspective: small (a few px), medium, large (well
/// over 2^15 px², the `i64` lane path), some through the near plane or far
/// off-screen (clipped pieces), with a varying per vertex.
fn scene(seed: u64, count: usize) -> (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let mut vertices = Vec::new();
    for t in 0..count {
        let size = [0.01, 0.1, 0.6, 3.0][t % 4];
        let centre = random_centre(&mut rng);
        for _ in 0..3 {
            let position = random_vertex(&mut rng, centre, size);
            let varying = random_varying(&mut rng, t);
            vertices.push(ClipVertex { position, varying });
        }
    }
    let triangles = crate::sequential_triangles(vertices.len());
    (vertices, triangles)
}

type Pixel = Option<(Vec4, f32, u32, bool)>;

fn forward(config: RasterConfig, rule: EdgeRule, seed: u64) -> (Buffer2d<Pixel>, u64) {
    let (vertices, triangles) = scene(seed, 120);
    let raster = Rasterizer::new(config).with_rule(rule);
    let shader = |f: &Fragment<Vec4>| -> Option<Pixel> {
        // Discard some fragments (by a pure function of the fragment).
        (f.varying.w as u32 % 7 != 3).then_some(Some((
            f.varying,
            f.depth,
            f.triangle,
            f.front_facing,
        )))
    };
    let mut target = Buffer2d::new(333, 217, None);
    let stats = raster.draw(&vertices, &triangles, &shader, None, &mut target);
    (target, stats.fragments_shaded)
}

fn deferred(rule: EdgeRule, seed: u64) -> Buffer2d<Option<(Vec3, f32, u32)>> {
    let (vertices, triangles) = scene(seed, 120);
    let positions: Vec<Vec4> = vertices.iter().map(|v| v.position).collect();
    let raster = Rasterizer::new(RasterConfig::default()).with_rule(rule);
    let mut target = Buffer2d::new(333, 217, None);
    raster.draw_deferred_x4(
        &positions,
        &triangles,
        &|_, _, v: &Visible| Some((v.barycentric, v.depth, v.triangle)),
        None,
        &mut target,
    );
    target
}

fn configs() -> Vec<RasterConfig> {
    let mut out = Vec::new();
    for interpolation in [
        Interpolation::Perspective,
        Interpolation::NoPerspective,
        Interpolation::Flat,
    ] {
        for (depth_test, cull) in [
            (DepthTest::Less, CullMode::None),
            (DepthTest::Always, CullMode::Back),
            (DepthTest::GreaterEqual, CullMode::Front),
        ] {
            out.push(RasterConfig {
                interpolation,
                depth_test,
                cull,
                clear_depth: if depth_test == DepthTest::GreaterEqual {
                    0.0
                } else {
                    1.0
                },
                ..RasterConfig::default()
            });
        }
    }
    out
}

#[test]
fn fast_paths_give_the_per_sample_fragments_bit_for_bit() {
    for seed in 1..4 {
        for config in configs() {
            let (fast, n_fast) = forward(config, EdgeRule::TopLeft, seed);
            let (reference, n_ref) = forward(config, EdgeRule::TopLeftPerSample, seed);
            assert_eq!(n_fast, n_ref, "{config:?}");
            assert!(n_ref > 10_000, "{n_ref} fragments");
            let differ = fast
                .as_slice()
                .iter()
                .zip(reference.as_slice())
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(differ, 0, "seed {seed} {config:?}");
        }
        assert_eq!(
            deferred(EdgeRule::TopLeft, seed),
            deferred(EdgeRule::TopLeftPerSample, seed)
        );
    }
}

#[test]
fn the_path_comparison_sees_a_coverage_change() {
    // Negative test: the overflowing i32 evaluator loses coverage on the
    // large triangles, and the comparison above sees it.
    let config = RasterConfig::default();
    let (broken, _) = forward(config, EdgeRule::I32FullEvaluation, 1);
    let (reference, _) = forward(config, EdgeRule::TopLeftPerSample, 1);
    let differ = broken
        .as_slice()
        .iter()
        .zip(reference.as_slice())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ > 100, "{differ}");
}

#[test]
fn deferred_depth_is_the_nearest_forward_fragments_depth() {
    // The resolve reads the winner's depth back from the depth buffer when
    // depth writes are on; it must be the bits the forward pass's nearest
    // fragment carries (with depth writes off it is recomputed).
    for seed in 1..4 {
        let (vertices, triangles) = scene(seed, 120);
        let positions: Vec<Vec4> = vertices.iter().map(|v| v.position).collect();
        for depth_write in [true, false] {
            let config = RasterConfig {
                depth_write,
                ..RasterConfig::default()
            };
            let raster = Rasterizer::new(config);
            let mut forward = Buffer2d::new(333, 217, None);
            raster.draw(
                &vertices,
                &triangles,
                &|f: &Fragment<Vec4>| Some(Some((f.depth.to_bits(), f.triangle))),
                None,
                &mut forward,
            );
            let mut deferred = Buffer2d::new(333, 217, None);
            raster.draw_deferred_x4(
                &positions,
                &triangles,
                &|_, _, v: &Visible| Some((v.depth.to_bits(), v.triangle)),
                None,
                &mut deferred,
            );
            let covered = forward.as_slice().iter().filter(|p| p.is_some()).count();
            assert!(covered > 10_000, "{covered}");
            assert_eq!(forward, deferred, "seed {seed}, depth_write {depth_write}");
        }
    }
}

/// A shader whose pixel is its fragment's triangle and facing, promised
/// per primitive ([`FragmentShader::primitive_pixel`]) when `promise`;
/// `broken`: the promise names the next triangle.
struct Faces<const ORDER_FREE: bool> {
    promise: bool,
    broken: bool,
}

impl<const ORDER_FREE: bool> FragmentShader<Vec4, Option<(u32, bool)>> for Faces<ORDER_FREE> {
    const ORDER_FREE: bool = ORDER_FREE;
    const PRIMITIVE_PIXEL: bool = true;

    fn shade(&self, f: &Fragment<Vec4>) -> Option<Option<(u32, bool)>> {
        Some(Some((f.triangle, f.front_facing)))
    }

    fn primitive_pixel(&self, triangle: u32, front_facing: bool) -> Option<Option<(u32, bool)>> {
        self.promise
            .then_some(Some((triangle + u32::from(self.broken), front_facing)))
    }
}

/// [`Faces`] with `PRIMITIVE_PIXEL` left `false`.
struct Unasked<const ORDER_FREE: bool>(Faces<ORDER_FREE>);

impl<const ORDER_FREE: bool> FragmentShader<Vec4, Option<(u32, bool)>> for Unasked<ORDER_FREE> {
    const ORDER_FREE: bool = ORDER_FREE;

    fn shade(&self, f: &Fragment<Vec4>) -> Option<Option<(u32, bool)>> {
        self.0.shade(f)
    }

    fn primitive_pixel(&self, triangle: u32, front_facing: bool) -> Option<Option<(u32, bool)>> {
        self.0.primitive_pixel(triangle, front_facing)
    }
}

fn faces<const ORDER_FREE: bool>(
    config: RasterConfig,
    seed: u64,
    shader: &Faces<ORDER_FREE>,
) -> (Buffer2d<Option<(u32, bool)>>, u64) {
    let (vertices, triangles) = scene(seed, 120);
    let raster = Rasterizer::new(config);
    let mut target = Buffer2d::new(333, 217, None);
    let stats = raster.draw(&vertices, &triangles, shader, None, &mut target);
    (target, stats.fragments_shaded)
}

#[test]
fn a_promised_primitive_pixel_gives_the_per_fragment_pixels() {
    fn check<const ORDER_FREE: bool>() {
        let shader = |promise, broken| Faces::<ORDER_FREE> { promise, broken };
        for seed in 1..4 {
            for config in configs() {
                let (promised, n) = faces(config, seed, &shader(true, false));
                let (reference, n_ref) = faces(config, seed, &shader(false, false));
                assert_eq!(n, n_ref, "{config:?}");
                assert!(n_ref > 10_000, "{n_ref} fragments");
                assert_eq!(promised, reference, "seed {seed} {config:?}");
                // Both facings on screen unless one is culled.
                let facing = |front| {
                    let is = |p: &&Option<(u32, bool)>| matches!(p, Some((_, f)) if *f == front);
                    reference.as_slice().iter().filter(is).count()
                };
                assert_eq!(facing(true) > 1000, config.cull != CullMode::Front);
                assert_eq!(facing(false) > 1000, config.cull != CullMode::Back);
                // The promise is what gets stored: a wrong one shows.
                let (broken, _) = faces(config, seed, &shader(true, true));
                let differ = broken
                    .as_slice()
                    .iter()
                    .zip(reference.as_slice())
                    .filter(|(a, b)| a != b)
                    .count();
                assert!(differ > 10_000, "{differ}");
                // Without `PRIMITIVE_PIXEL` nobody asks: the per-fragment pixels.
                let raster = Rasterizer::new(config);
                let (vertices, triangles) = scene(seed, 120);
                let unasked = Unasked(shader(true, true));
                let mut target = Buffer2d::new(333, 217, None);
                raster.draw(&vertices, &triangles, &unasked, None, &mut target);
                assert_eq!(target, reference, "seed {seed} {config:?}");
            }
        }
    }
    check::<false>();
    check::<true>();
}
