//! A watertight, perspective-correct, parallel CPU triangle rasterizer,
//! generic over the interpolated attributes.
//!
//! # What it is
//!
//! `lucerna-raster` turns triangles in homogeneous clip space, each vertex
//! carrying any [`Varying`] (a type with a weighted sum), into fragments:
//! a pixel position, a depth, the interpolated varyings and the triangle id,
//! handed to a [`FragmentShader`] that returns a pixel of any type (or
//! discards). A deferred mode ([`Rasterizer::draw_deferred`]) first finds the
//! nearest triangle of every pixel and then calls a resolve function exactly
//! once per covered pixel, with perspective-correct barycentrics
//! ([`Visible`]); [`Rasterizer::draw_deferred_per_primitive`] instead
//! resolves each tile's visible primitives in one call ([`Winner`]s, one
//! value each, for stages with one value per triangle such as flat shading).
//!
//! # What it is not
//!
//! It knows nothing of lighting, colour spaces, textures or samplers; it has
//! no blending, no stencil, no MSAA / coverage masks, no lines or points, and
//! no vertex stage (the caller transforms vertices to clip space once per
//! vertex). Depth is `f32`.
//!
//! # Conventions
//!
//! * **Clip space → NDC → window.** NDC = `xyz / w`. Window
//!   `x = (ndc.x * 0.5 + 0.5) * width`, `y = (0.5 - ndc.y * 0.5) * height`:
//!   NDC `y = +1` is the **top** row, and `y = 0` is the top row of the
//!   image. Pixel `(x, y)` has its centre at `(x + 0.5, y + 0.5)`; coverage is
//!   sampled at pixel centres only.
//! * **Depth.** [`ClipDepth::NegativeOneToOne`] (OpenGL, default): visible
//!   `-w <= z <= w`, depth `= z / w * 0.5 + 0.5`. [`ClipDepth::ZeroToOne`]:
//!   visible `0 <= z <= w`, depth `= z / w` (use with [`DepthTest::Greater`]
//!   and `clear_depth = 0` for reversed-Z). Depth is interpolated linearly in
//!   screen space and clamped to `[0, 1]`. Its plane is evaluated in `f32`
//!   from a vertex whose depth is at most twice the triangle's smallest
//!   (setup rotates the vertex order where needed), so the rounding error is
//!   relative to the pixel's own depth, not to the largest vertex depth:
//!   reversed-Z keeps its precision far away even on near-clipped triangles,
//!   whose new vertices have depth 1.
//! * **Clipping.** Triangles are clipped in homogeneous space against the
//!   near and far planes (so triangles through or behind the eye are
//!   correct), and against the guard band in x / y only when they reach
//!   beyond it. Clipped pieces keep barycentrics with respect to the original
//!   triangle and report the original triangle index. Intersections are always
//!   computed from the inside vertex, so an edge shared by two clipped
//!   triangles is cut at the same point in both.
//! * **Snapping.** Window coordinates are snapped to fixed point with 8
//!   sub-pixel bits (D3D11's 16.8), through one projection function for every
//!   vertex, so a shared vertex snaps identically in every triangle.
//!   Triangles whose snapped area is zero are dropped.
//! * **Fill rule.** Top-left (D3D / Vulkan): a sample exactly on an edge is
//!   covered only if the edge is a top edge (horizontal, interior below) or a
//!   left edge (interior to its right). The rule is antisymmetric, so two
//!   triangles sharing an edge cover every sample on it exactly once, and a
//!   closed mesh covers every sample exactly once per layer.
//! * **Winding.** [`FrontFace::CounterClockwise`] means counter-clockwise as
//!   seen on screen (NDC, y up), like OpenGL.
//! * **Guard band and the overflow bound.** Triangles must stay within
//!   [`GUARD_BAND_PX`] = 2^15 px beyond each side of the viewport, otherwise
//!   they are clipped in x / y; targets are at most [`MAX_TARGET_SIZE`] =
//!   2^20 px on a side. So every window coordinate satisfies
//!   `|c| <= 2^20 + 2^15 < 2^21` px, i.e. `< 2^29` in 16.8 fixed point (it
//!   fits an `i32`). Edge function coefficients are differences of two
//!   coordinates, `|a|, |b| < 2^30`; the constant `c = -(a·x + b·y)` is
//!   below `2^60`, and an evaluation `a·px + b·py + c` at a sample inside the
//!   target (`|p| < 2^28`) stays below `2^59 + 2^59 + 2^60 = 2^61` in
//!   magnitude: **`i64` never overflows**, and every edge value is exact.
//!   Incremental stepping along a row adds exact integers, so it equals full
//!   evaluation bit for bit (unlike `f32` stepping, which cracks fans).
//!   `i32` edge functions would not do: with 8 sub-pixel bits they overflow
//!   once a triangle exceeds about 181 px (the tests keep such an evaluator
//!   as a negative test).
//! * **Interpolation.** [`Interpolation::Perspective`] weights are
//!   `E_i / w_i` normalised, where `E_i` are the exact edge values;
//!   [`Interpolation::NoPerspective`] uses `E_i` normalised (for clipped
//!   pieces, the clip-space barycentrics of the piece vertices are then
//!   interpolated affinely); [`Interpolation::Flat`] takes the
//!   [`ProvokingVertex`]'s value unchanged.
//! * **Order and determinism.** Fragments of one pixel arrive in submission
//!   order. Tiles of 64×64 pixels are rasterized in parallel on the current
//!   rayon pool; per-pixel arithmetic does not depend on the tiling or the
//!   thread count, so output is bit-identical for 1, 2 or N threads.
//!
//! # Pipeline
//!
//! 1. **Per vertex** (parallel): outcodes against the view volume and the
//!    guard band; vertices that need no clipping are projected and snapped
//!    once, however many triangles share them.
//! 2. **Per triangle** (parallel, chunks of 4096 in submission order):
//!    trivial reject, near / far / guard-band clipping only when needed,
//!    snapped-area culling, a depth plane, and a counting sort of the
//!    primitives into 64×64 tiles. Concatenating the chunks in order gives
//!    per-tile lists in submission order, whatever the thread count.
//! 3. **Per tile** (parallel): tile-local colour and depth (cleared per tile,
//!    reused per thread, written to the target once); per primitive, 8×8
//!    blocks are rejected or accepted whole from the edge values at their
//!    corners, partial blocks test samples with exact incremental integer
//!    stepping; the early depth test runs before any interpolation or
//!    shading. [`Rasterizer::draw_deferred`] keeps only depth and a
//!    primitive id per pixel, then resolves each covered pixel once.
//!
//! Besides the contract's entry points, [`Rasterizer::draw_depth`] renders
//! depth only (a z pre-pass or shadow map).
//!
//! # Example
//!
//! ```
//! use glam::{Vec3, Vec4};
//! use lucerna_raster::{Buffer2d, ClipVertex, Fragment, RasterConfig, Rasterizer};
//!
//! // One counter-clockwise triangle carrying a colour per vertex.
//! let vertices = [
//!     ClipVertex { position: Vec4::new(-0.8, -0.8, 0.0, 1.0), varying: Vec3::X },
//!     ClipVertex { position: Vec4::new(0.8, -0.8, 0.0, 1.0), varying: Vec3::Y },
//!     ClipVertex { position: Vec4::new(0.0, 0.8, 0.0, 1.0), varying: Vec3::Z },
//! ];
//! let mut image = Buffer2d::new(64, 64, Vec3::ZERO);
//! let rasterizer = Rasterizer::new(RasterConfig::default());
//! let shader = |f: &Fragment<Vec3>| Some(f.varying);
//! let stats = rasterizer.draw(&vertices, &[[0, 1, 2]], &shader, Vec3::ZERO, &mut image);
//! assert_eq!(stats.triangles_submitted, 1);
//! assert!(stats.fragments_shaded > 1000);
//! // Near the bottom-left corner the colour is mostly the first vertex's.
//! let c = image.get(12, 49);
//! assert!(c.x > 0.7 && (c.x + c.y + c.z - 1.0).abs() < 1e-5);
//! ```

#![forbid(unsafe_code)]

mod buffer;
mod raster;
mod rasterizer;
mod setup;
mod types;
mod varying;

#[cfg(test)]
mod tests;

pub use buffer::Buffer2d;
pub use rasterizer::Rasterizer;
pub use setup::{GUARD_BAND_PX, MAX_TARGET_SIZE};
pub use types::{
    ClipDepth, ClipVertex, CullMode, DepthTest, DrawStats, Fragment, FragmentRow, FragmentShader,
    FrontFace, Interpolation, PrimitiveResolve, ProvokingVertex, ROW_LANES, RasterConfig, Resolve,
    RowWeights, Visible, VisibleRow, Winner,
};
pub use varying::Varying;

/// The index list of non-indexed input: `[0, 1, 2], [3, 4, 5], ...`
/// (`vertex_count / 3` triangles; a trailing partial triangle is ignored).
pub fn sequential_triangles(vertex_count: usize) -> Vec<[u32; 3]> {
    (0..vertex_count / 3)
        .map(|t| {
            let i = (t * 3) as u32;
            [i, i + 1, i + 2]
        })
        .collect()
}
