//! Drawing a tile's front faces before its back faces (shaders that are
//! `FragmentShader::ORDER_FREE`) against drawing in submission order: the
//! same pixels, with ties in depth between a front and a back face.

use glam::Vec4;

use super::support::{Rng, random_centre, random_varying, random_vertex};
use crate::{
    Buffer2d, ClipDepth, ClipVertex, CullMode, DepthTest, Fragment, FragmentShader, Interpolation,
    RasterConfig, Rasterizer,
};

/// Random triangles in perspective (small, medium, large, some through the
/// near plane or far off-screen), each with a random varying; every third
/// one is submitted again later with the opposite winding and another
/// varying, so front and back faces tie in depth over whole triangles.
pub(super) fn scene(seed: u64, count: usize) -> (Vec<ClipVertex<Vec4>>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut twins = Vec::new();
    for t in 0..count {
        let size = [0.02, 0.15, 0.6, 3.0][t % 4];
        let centre = random_centre(&mut rng);
        let base = vertices.len() as u32;
        for _ in 0..3 {
            let position = random_vertex(&mut rng, centre, size);
            let varying = random_varying(&mut rng, t);
            vertices.push(ClipVertex { position, varying });
        }
        triangles.push([base, base + 1, base + 2]);
        if t % 3 == 0 {
            twins.push(base);
        }
    }
    // The twins, after all originals: a back face tied with an earlier
    // front face, or a front face tied with an earlier back face.
    for base in twins {
        let mut twin = [base, base + 2, base + 1].map(|i| vertices[i as usize]);
        for v in &mut twin {
            v.varying += Vec4::new(0.5, 1.0, 7.0, 1000.0);
        }
        let first = vertices.len() as u32;
        vertices.extend(twin);
        triangles.push([first, first + 1, first + 2]);
    }
    (vertices, triangles)
}

type Pixel = Option<(Vec4, f32, u32, bool)>;

/// The fragment as the pixel; `FREE` is its `ORDER_FREE` (true: it never
/// discards, and the pixel is a function of the fragment).
struct Recorder<const FREE: bool>;

impl<const FREE: bool> FragmentShader<Vec4, Pixel> for Recorder<FREE> {
    const ORDER_FREE: bool = FREE;

    fn shade(&self, f: &Fragment<Vec4>) -> Option<Pixel> {
        Some(Some((f.varying, f.depth, f.triangle, f.front_facing)))
    }
}

fn configs() -> Vec<RasterConfig> {
    let mut out = Vec::new();
    for cull in [CullMode::None, CullMode::Back, CullMode::Front] {
        for (depth_test, clip_depth, clear_depth) in [
            (DepthTest::Less, ClipDepth::NegativeOneToOne, 1.0),
            (DepthTest::Greater, ClipDepth::ZeroToOne, 0.0),
        ] {
            for interpolation in [Interpolation::Perspective, Interpolation::Flat] {
                out.push(RasterConfig {
                    cull,
                    depth_test,
                    clip_depth,
                    clear_depth,
                    interpolation,
                    ..RasterConfig::default()
                });
            }
        }
    }
    // Configurations that must keep submission order (not a strict test,
    // or no depth writes): drawn the same either way.
    for (depth_test, depth_write) in [(DepthTest::LessEqual, true), (DepthTest::Less, false)] {
        out.push(RasterConfig {
            depth_test,
            depth_write,
            ..RasterConfig::default()
        });
    }
    out
}

fn draw<S: FragmentShader<Vec4, Pixel>>(
    config: RasterConfig,
    seed: u64,
    shader: &S,
) -> (Buffer2d<Pixel>, u64) {
    draw_with(Rasterizer::new(config), seed, shader)
}

fn draw_with<S: FragmentShader<Vec4, Pixel>>(
    raster: Rasterizer,
    seed: u64,
    shader: &S,
) -> (Buffer2d<Pixel>, u64) {
    let (vertices, triangles) = scene(seed, 160);
    let mut target = Buffer2d::new(331, 219, None);
    let stats = raster.draw(&vertices, &triangles, shader, None, &mut target);
    (target, stats.fragments_shaded)
}

fn differing(a: &Buffer2d<Pixel>, b: &Buffer2d<Pixel>) -> usize {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .filter(|(a, b)| a != b)
        .count()
}

#[test]
fn front_faces_first_gives_the_submission_order_pixels() {
    // One test, run sequentially: the broken variant below flips a
    // process-wide switch that only `ORDER_FREE` draws read.
    let mut reordered = 0;
    for seed in 1..4 {
        for config in configs() {
            let (ordered, n_ordered) = draw(config, seed, &Recorder::<false>);
            let (free, n_free) = draw(config, seed, &Recorder::<true>);
            let covered = ordered.as_slice().iter().filter(|p| p.is_some()).count();
            assert!(covered > 10_000, "{covered} pixels");
            assert_eq!(differing(&ordered, &free), 0, "seed {seed} {config:?}");
            // Another order shades other fragments (here, with back faces
            // in front of front faces, not always fewer).
            reordered += usize::from(n_free != n_ordered);
        }
    }
    // Every draw with both facings and a strict test with depth writes.
    assert_eq!(reordered, 12, "{reordered} reordered draws");
    // On a closed mesh the back faces are hidden: drawn after the front
    // faces, none is shaded.
    let mesh = super::support::uv_sphere(24, 12);
    let clip = super::support::orthographic(&mesh, Rng::new(5).rotation());
    // (`orthographic` keeps z, so its far side is nearest under `Less`:
    // flipped, the outward faces are the near ones.)
    let vertices: Vec<ClipVertex<Vec4>> = clip
        .iter()
        .enumerate()
        .map(|(i, &p)| ClipVertex {
            position: Vec4::new(p.x, p.y, -p.z, p.w),
            varying: Vec4::splat(i as f32),
        })
        .collect();
    let raster = Rasterizer::new(RasterConfig::default());
    let mut most_in_order = 0;
    // In the mesh's order and reversed (which faces come first differs).
    for reversed in [false, true] {
        let mut triangles = mesh.triangles.clone();
        if reversed {
            triangles.reverse();
        }
        let mut sphere = [0, 1].map(|_| Buffer2d::new(256, 256, None));
        let n_ordered = raster
            .draw(
                &vertices,
                &triangles,
                &Recorder::<false>,
                None,
                &mut sphere[0],
            )
            .fragments_shaded;
        let n_free = raster
            .draw(
                &vertices,
                &triangles,
                &Recorder::<true>,
                None,
                &mut sphere[1],
            )
            .fragments_shaded;
        let visible = sphere[0].as_slice().iter().filter(|p| p.is_some()).count() as u64;
        assert_eq!(differing(&sphere[0], &sphere[1]), 0);
        assert_eq!(n_free, visible, "{n_free} shaded, {visible} visible");
        most_in_order = most_in_order.max(n_ordered * 100 / visible);
    }
    assert!(
        most_in_order > 125,
        "{most_in_order} % of the visible pixels shaded in order"
    );
    // The tie rule matters: with ties won by the later submission the
    // twins' pixels change.
    let broken_raster = Rasterizer::new(RasterConfig::default()).with_later_ties_win();
    let (ordered, _) = draw_with(broken_raster.clone(), 1, &Recorder::<false>);
    let (broken, _) = draw_with(broken_raster, 1, &Recorder::<true>);
    let differ = differing(&ordered, &broken);
    assert!(differ > 1000, "{differ}");
}

/// The visibility pass of the deferred draws also walks a tile's front
/// faces before its back faces (with a strict test and depth writes): its
/// winner at every pixel is the triangle the forward draw in submission
/// order keeps, ties in depth between twins included, and its barycentrics
/// and depth those of that triangle.
#[test]
fn the_visibility_pass_keeps_the_submission_order_winners() {
    let mut covered_total = 0;
    for seed in 1..4 {
        for config in configs() {
            let (forward, _) = draw(config, seed, &Recorder::<false>);
            let deferred = visible(Rasterizer::new(config), seed);
            let mut covered = 0;
            for (f, d) in forward.as_slice().iter().zip(deferred.as_slice()) {
                assert_eq!(
                    f.map(|(_, _, triangle, front)| (triangle, front)),
                    d.map(|v| (v.triangle, v.front_facing)),
                    "seed {seed} {config:?}"
                );
                if let (Some((_, depth, _, _)), Some(v)) = (f, d) {
                    assert_eq!(depth.to_bits(), v.depth.to_bits());
                    covered += 1;
                }
            }
            covered_total += covered;
        }
    }
    assert!(covered_total > 300_000, "{covered_total} pixels compared");
    // The tie rule matters here too: with ties won by the later
    // submission the twins' pixels change.
    let sound = visible(Rasterizer::new(RasterConfig::default()), 1);
    let broken = visible(
        Rasterizer::new(RasterConfig::default()).with_later_ties_win(),
        1,
    );
    let differ = sound
        .as_slice()
        .iter()
        .zip(broken.as_slice())
        .filter(|(a, b)| a.map(|v| v.triangle) != b.map(|v| v.triangle))
        .count();
    assert!(differ > 1000, "{differ}");
}

/// The deferred draw of `scene(seed, 160)`: each pixel's [`Visible`].
fn visible(raster: Rasterizer, seed: u64) -> Buffer2d<Option<crate::Visible>> {
    let (vertices, triangles) = scene(seed, 160);
    let positions: Vec<Vec4> = vertices.iter().map(|v| v.position).collect();
    let mut target = Buffer2d::new(331, 219, None);
    raster.draw_deferred(
        &positions,
        &triangles,
        &|_, _, v: &crate::Visible| Some(*v),
        None,
        &mut target,
    );
    target
}
