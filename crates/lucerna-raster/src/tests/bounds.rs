//! The back-face pass's block bounds (`BlockBounds`: in an `ORDER_FREE`
//! draw, back faces skip the 8×8 blocks whose stored depths they all lie
//! beyond) against drawing without them: the same pixels and the same
//! shader calls for every depth test, cull mode and clear depth, depth
//! writes on and off, on random scenes with clipped pieces and exact
//! front/back ties, and on closed spheres (where most blocks are
//! skipped, or whose small triangles' boxes are skipped whole); the three
//! deliberately wrong skips differ.

use glam::{DVec3, Vec4};

use super::reorder::scene;
use super::support::{Rng, uv_sphere};
use crate::raster::BoundsVariant;
use crate::{
    Buffer2d, ClipDepth, ClipVertex, CullMode, DepthTest, Fragment, FragmentShader, RasterConfig,
    Rasterizer,
};

type Pixel = Option<(Vec4, f32, u32, bool)>;

/// The fragment as the pixel; order-free (never discards, the pixel is a
/// function of the fragment), so `draw` reorders and uses the bounds.
struct Recorder;

impl FragmentShader<Vec4, Pixel> for Recorder {
    const ORDER_FREE: bool = true;

    fn shade(&self, f: &Fragment<Vec4>) -> Option<Pixel> {
        Some(Some((f.varying, f.depth, f.triangle, f.front_facing)))
    }
}

/// The reorder tests' random perspective scene (large, clipped and tied
/// front/back triangles), then large screen-parallel triangles of constant
/// depth, each drawn three times (twice clockwise, then counter-clockwise):
/// exact ties in depth over whole blocks, which the front face wins when it
/// is drawn first and the first back face must take back.
fn tied_scene(seed: u64) -> (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>) {
    let (mut vertices, mut triangles) = scene(seed, 160);
    let mut rng = Rng::new(seed ^ 0x5eed);
    for t in 0..10 {
        let z = rng.range(-0.9, 0.9) as f32;
        let (cx, cy) = (rng.range(-0.6, 0.6) as f32, rng.range(-0.6, 0.6) as f32);
        let corners = [(-0.5, -0.4), (0.6, -0.3), (0.0, 0.6)].map(|(dx, dy)| (cx + dx, cy + dy));
        for (copy, order) in [[0, 2, 1], [0, 2, 1], [0, 1, 2]].into_iter().enumerate() {
            let base = vertices.len() as u32;
            for k in order {
                let (x, y) = corners[k];
                vertices.push(ClipVertex {
                    position: Vec4::new(x, y, z, 1.0),
                    varying: Vec4::new(copy as f32, k as f32, 0.5, (1000 + t) as f32),
                });
            }
            triangles.push([base, base + 1, base + 2]);
        }
    }
    (vertices, triangles)
}

/// A closed uv sphere in perspective (eye 2.5 units away; OpenGL depth, or
/// `reversed`: reversed-Z with an infinite far plane), randomly rotated:
/// its back faces lie behind its front faces in every interior block.
fn sphere_scene(seed: u64, reversed: bool, slices: u32) -> (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>) {
    let mesh = uv_sphere(slices, slices / 2);
    let rotation = Rng::new(seed).rotation();
    let (near, far) = (0.1f64, 100.0f64);
    let vertices = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let p: DVec3 = rotation * p;
            let view_z = p.z - 2.5;
            let position = Vec4::new(
                (p.x * 1.8) as f32,
                (p.y * 2.4) as f32,
                if reversed {
                    near as f32
                } else {
                    (-(far + near) / (far - near) * view_z - 2.0 * far * near / (far - near)) as f32
                },
                -view_z as f32,
            );
            let varying = Vec4::new(i as f32, p.x as f32, p.y as f32, 1.0);
            ClipVertex { position, varying }
        })
        .collect();
    (vertices, mesh.triangles)
}

/// A near quad over pixel columns 0–31 (both windings), then per block row
/// a small triangle behind it over columns 28–36 (clockwise first, then
/// counter-clockwise, tied in depth): the back face's box starts in a block
/// the quad covers and ends in one that is partly background, where it must
/// take its tied pixels back from its front twin.
fn straddle_scene() -> (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>) {
    let ndc =
        |x: f32, y: f32, z: f32| Vec4::new(2.0 * x / 331.0 - 1.0, 1.0 - 2.0 * y / 219.0, z, 1.0);
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut push = |corners: [Vec4; 3], id: f32| {
        let base = vertices.len() as u32;
        for (k, position) in corners.into_iter().enumerate() {
            let varying = Vec4::new(id, k as f32, 0.0, 1.0);
            vertices.push(ClipVertex { position, varying });
        }
        triangles.push([base, base + 1, base + 2]);
    };
    let quad = [(0.0, 0.0), (32.0, 0.0), (32.0, 219.0), (0.0, 219.0)].map(|(x, y)| ndc(x, y, -0.5));
    for (i, [a, b, c]) in [[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]]
        .into_iter()
        .enumerate()
    {
        push([quad[a], quad[b], quad[c]], i as f32);
    }
    for row in 0..27 {
        let y = row as f32 * 8.0 + 0.3;
        let (a, b, c) = (
            ndc(28.0, y, 0.5),
            ndc(36.6, y, 0.5),
            ndc(28.0, y + 6.0, 0.5),
        );
        push([a, b, c], 100.0 + row as f32);
        push([a, c, b], 200.0 + row as f32);
    }
    (vertices, triangles)
}

fn configs() -> Vec<RasterConfig> {
    let mut out = Vec::new();
    for cull in [CullMode::None, CullMode::Back, CullMode::Front] {
        for (depth_test, clip_depth, clear_depth) in [
            (DepthTest::Less, ClipDepth::NegativeOneToOne, 1.0),
            (DepthTest::Greater, ClipDepth::ZeroToOne, 0.0),
            // Clear depths inside the range: bounds start there.
            (DepthTest::Less, ClipDepth::NegativeOneToOne, 0.7),
            (DepthTest::Greater, ClipDepth::ZeroToOne, 0.4),
            // Not reordered: no bounds (the same code path either way).
            (DepthTest::LessEqual, ClipDepth::NegativeOneToOne, 1.0),
            (DepthTest::Always, ClipDepth::NegativeOneToOne, 1.0),
        ] {
            for depth_write in [true, false] {
                out.push(RasterConfig {
                    cull,
                    depth_test,
                    clip_depth,
                    clear_depth,
                    depth_write,
                    ..RasterConfig::default()
                });
            }
        }
    }
    out
}

type Scene = (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>);

fn draw(config: RasterConfig, variant: BoundsVariant, scene: &Scene) -> (Buffer2d<Pixel>, u64) {
    let raster = Rasterizer::new(config).with_bounds(variant);
    let mut target = Buffer2d::new(331, 219, None);
    let stats = raster.draw(&scene.0, &scene.1, &Recorder, None, &mut target);
    (target, stats.fragments_shaded)
}

/// Pixels that differ between drawing without skips and with `variant`,
/// whether the numbers of shader calls differ, and the pixels covered.
fn compare(config: RasterConfig, variant: BoundsVariant, scene: &Scene) -> (usize, bool, usize) {
    let (reference, n_reference) = draw(config, BoundsVariant::Off, scene);
    let (other, n_other) = draw(config, variant, scene);
    let covered = reference.as_slice().iter().filter(|p| p.is_some()).count();
    let differ = reference
        .as_slice()
        .iter()
        .zip(other.as_slice())
        .filter(|(a, b)| a != b)
        .count();
    (differ, n_reference != n_other, covered)
}

#[test]
fn skipping_blocks_changes_no_pixel_and_no_shader_call() {
    let scenes = [
        tied_scene(1),
        tied_scene(7),
        sphere_scene(3, false, 24),
        sphere_scene(11, true, 24),
        // Small triangles: boxes of at most 64 px (walked sample by sample).
        sphere_scene(5, false, 128),
        straddle_scene(),
    ];
    for (s, scene) in scenes.iter().enumerate() {
        let mut covered = 0;
        for config in configs() {
            let (differ, calls_differ, pixels) = compare(config, BoundsVariant::Sound, scene);
            assert_eq!((differ, calls_differ), (0, false), "scene {s} {config:?}");
            covered += pixels;
        }
        assert!(covered > 100_000, "scene {s}: {covered} pixels");
    }
}

#[test]
fn wrong_skips_are_caught() {
    let less = RasterConfig::default();
    let greater = RasterConfig {
        depth_test: DepthTest::Greater,
        clip_depth: ClipDepth::ZeroToOne,
        clear_depth: 0.0,
        ..less
    };
    let scene = tied_scene(1);
    for config in [less, greater] {
        // Skipping where the corners tie the bound loses the first back
        // face's claim on a tied pixel.
        let (ties, _, covered) = compare(config, BoundsVariant::SkipTies, &scene);
        // One corner beyond the bound says nothing about the others.
        let (one_corner, _, _) = compare(config, BoundsVariant::OneCorner, &scene);
        eprintln!(
            "{:?}: {covered} px covered, skip ties {ties} px, one corner {one_corner} px",
            config.depth_test
        );
        assert!(covered > 10_000, "{covered} {config:?}");
        // Under `Greater` the tied triangles (z in [-0.9, 0.9]) are mostly
        // clipped or hidden.
        if config.depth_test == DepthTest::Less {
            assert!(ties > 1000, "{ties} {config:?}");
        }
        assert!(one_corner > 30, "{one_corner} {config:?}");
    }
    // A small primitive's box may touch several blocks: every one counts.
    let (first_block, _, _) = compare(less, BoundsVariant::FirstBlock, &straddle_scene());
    eprintln!("first block only: {first_block} px");
    assert!(first_block > 10, "{first_block}");
}
