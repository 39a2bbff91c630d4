//! The per-block depth bounds of `Rasterizer::draw` (`BlockBounds`) against
//! drawing without them: the same pixels and the same shader calls, for
//! every depth test, cull mode, depth writes on and off, in and out of
//! submission order, with discards; the two deliberately wrong variants
//! differ.

use glam::Vec4;

use super::reorder::scene;
use super::support::Rng;
use crate::raster::BoundsVariant;
use crate::{
    Buffer2d, ClipDepth, ClipVertex, CullMode, DepthTest, Fragment, FragmentShader, RasterConfig,
    Rasterizer,
};

type Pixel = Option<(Vec4, f32, u32, bool)>;

/// The fragment as the pixel; `FREE` is its `ORDER_FREE`, `DISCARD` makes
/// it discard a pattern of fragments (so blocks are covered but not kept).
struct Recorder<const FREE: bool, const DISCARD: bool>;

impl<const FREE: bool, const DISCARD: bool> FragmentShader<Vec4, Pixel>
    for Recorder<FREE, DISCARD>
{
    const ORDER_FREE: bool = FREE;

    fn shade(&self, f: &Fragment<Vec4>) -> Option<Pixel> {
        if DISCARD && (f.x / 3 + f.y / 5 + f.triangle).is_multiple_of(7) {
            return None;
        }
        Some(Some((f.varying, f.depth, f.triangle, f.front_facing)))
    }
}

/// The reorder tests' random perspective scene (large, clipped and tied
/// front/back triangles), then large screen-parallel triangles of constant
/// depth, each drawn three times (twice one winding, then the other): exact
/// ties in depth over whole blocks, which a bound that skips on equality
/// gets wrong under `LessEqual` and out of submission order.
fn tied_scene(seed: u64) -> (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>) {
    let (mut vertices, mut triangles) = scene(seed, 160);
    let mut rng = Rng::new(seed ^ 0x5eed);
    for t in 0..10 {
        let z = rng.range(-0.9, 0.9) as f32;
        let (cx, cy) = (rng.range(-0.6, 0.6) as f32, rng.range(-0.6, 0.6) as f32);
        let corners = [(-0.5, -0.4), (0.6, -0.3), (0.0, 0.6)].map(|(dx, dy)| (cx + dx, cy + dy));
        // Clockwise on screen (back faces) twice, then counter-clockwise: out
        // of submission order the front face is drawn first, and the first
        // back face must still win the tie.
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

fn configs() -> Vec<RasterConfig> {
    let mut out = Vec::new();
    for cull in [CullMode::None, CullMode::Back, CullMode::Front] {
        for (depth_test, clip_depth, clear_depth) in [
            (DepthTest::Less, ClipDepth::NegativeOneToOne, 1.0),
            (DepthTest::LessEqual, ClipDepth::NegativeOneToOne, 1.0),
            (DepthTest::Greater, ClipDepth::ZeroToOne, 0.0),
            (DepthTest::GreaterEqual, ClipDepth::ZeroToOne, 0.0),
            (DepthTest::Always, ClipDepth::NegativeOneToOne, 1.0),
            // A clear depth inside the range: bounds start below 1.
            (DepthTest::Less, ClipDepth::NegativeOneToOne, 0.7),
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

fn draw<S: FragmentShader<Vec4, Pixel>>(
    config: RasterConfig,
    variant: BoundsVariant,
    seed: u64,
    shader: &S,
) -> (Buffer2d<Pixel>, u64) {
    let (vertices, triangles) = tied_scene(seed);
    let raster = Rasterizer::new(config).with_bounds(variant);
    let mut target = Buffer2d::new(331, 219, None);
    let stats = raster.draw(&vertices, &triangles, shader, None, &mut target);
    (target, stats.fragments_shaded)
}

/// Pixels that differ between the sound bounds and `variant`, and whether
/// the numbers of shader calls differ.
fn compare<S: FragmentShader<Vec4, Pixel>>(
    config: RasterConfig,
    variant: BoundsVariant,
    seed: u64,
    shader: &S,
) -> (usize, bool) {
    let (sound, n_sound) = draw(config, BoundsVariant::Sound, seed, shader);
    let (other, n_other) = draw(config, variant, seed, shader);
    let covered = sound.as_slice().iter().filter(|p| p.is_some()).count();
    assert!(covered > 10_000, "{covered} pixels");
    let differ = sound
        .as_slice()
        .iter()
        .zip(other.as_slice())
        .filter(|(a, b)| a != b)
        .count();
    (differ, n_sound != n_other)
}

#[test]
fn block_bounds_change_no_pixel_and_no_shader_call() {
    for seed in [1, 7] {
        for config in configs() {
            for (name, result) in [
                (
                    "in order",
                    compare(config, BoundsVariant::Off, seed, &Recorder::<false, false>),
                ),
                (
                    "reordered",
                    compare(config, BoundsVariant::Off, seed, &Recorder::<true, false>),
                ),
                (
                    "discards",
                    compare(config, BoundsVariant::Off, seed, &Recorder::<false, true>),
                ),
            ] {
                assert_eq!(result, (0, false), "seed {seed} {name} {config:?}");
            }
        }
    }
}

#[test]
fn wrong_bounds_are_caught() {
    let less = RasterConfig::default();
    let less_equal = RasterConfig {
        depth_test: DepthTest::LessEqual,
        ..less
    };
    let greater = RasterConfig {
        depth_test: DepthTest::Greater,
        clip_depth: ClipDepth::ZeroToOne,
        clear_depth: 0.0,
        ..less
    };
    // Tightening with the nearest depth skips blocks with visible samples.
    for config in [less, greater] {
        let (differ, _) = compare(
            config,
            BoundsVariant::NearestTightens,
            1,
            &Recorder::<false, false>,
        );
        eprintln!("nearest tightens, {:?}: {differ} px", config.depth_test);
        assert!(differ > 100, "{differ} {config:?}");
    }
    // Skipping on equality loses the later of two tied triangles under
    // `LessEqual`, and the earlier back face drawn after a tied front face.
    let (differ, _) = compare(
        less_equal,
        BoundsVariant::NoMargin,
        1,
        &Recorder::<false, false>,
    );
    eprintln!("no margin, LessEqual: {differ} px");
    assert!(differ > 100, "{differ} LessEqual");
    let (differ, _) = compare(less, BoundsVariant::NoMargin, 1, &Recorder::<true, false>);
    eprintln!("no margin, reordered: {differ} px");
    assert!(differ > 100, "{differ} reordered");
}
