//! The three shading strategies as placements of
//! [`lucerna_reflection::shade`] around the rasterizer.
//!
//! Every frame: (1) the vertex stage merges all objects into one vertex and
//! triangle list in world space (positions by `world_from_object`, normals
//! by its inverse transpose) with clip-space positions, in parallel in fixed
//! chunks, materialising only what the method reads; (2) one draw call
//! renders it. Flat lights each face the first time one of its fragments is
//! shaded (an atomic per face caches the result, so a face is lit at most
//! once and faces that produce no fragment are never lit), or, where
//! triangles are tiny, draws deferred and lights each tile's visible faces
//! four at a time; Gouraud
//! transforms and lights each (shared, welded) vertex once in one fused
//! parallel pass straight into the rasterizer's vertices and interpolates
//! the clamped colour; Phong uses the rasterizer's deferred mode, so every
//! visible pixel is lit exactly once.

use std::borrow::Cow;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

use glam::{BVec4A, Mat3, Mat4, Vec3, Vec4};
use lucerna_mesh::{Aabb, Weighting};
use lucerna_raster::{
    Buffer2d, ClipVertex, Fragment, FragmentRow, FragmentShader, Interpolation, PrimitiveResolve,
    ROW_LANES, RasterConfig, Rasterizer, Resolve, RowWeights, Varying, Visible, VisibleRow, Winner,
};
use lucerna_reflection::{Light, Material, Specular, Vec3x4, shade, shade_x4, shade_x8};
use rayon::prelude::*;

use crate::{Camera, Encoding, FlatNormal, Frame, Method, RenderOptions, Scene, StageTimings};

/// Vertices per parallel work item in the per-vertex passes.
const VERTEX_CHUNK: usize = 4096;

/// Renders one frame of `scene` with `options` (clamped into range first,
/// see [`RenderOptions::clamped`]), on the current rayon thread pool.
///
/// Without supersampling the fragment stage writes the final 8-bit pixels
/// directly; with `ssaa > 1` it renders a linear frame k× larger, resolves
/// it with a box filter in linear light and encodes that (the linear frame
/// is returned in [`Frame::linear`]). The output is bit-identical for any
/// thread count.
#[must_use]
pub fn render(scene: &Scene, options: &RenderOptions) -> Frame {
    render_impl(
        scene,
        &options.clamped(),
        false,
        NormalInterpolation::Renormalize,
    )
}

/// Like [`render`], but always through the linear f32 frame, which is
/// returned in [`Frame::linear`] (for EXR and 16-bit output).
#[must_use]
pub fn render_linear(scene: &Scene, options: &RenderOptions) -> Frame {
    render_impl(
        scene,
        &options.clamped(),
        true,
        NormalInterpolation::Renormalize,
    )
}

/// [`render`] into an existing `frame`, reusing its memory: the 8-bit
/// pixels (and, without supersampling, the linear frame) are drawn into
/// `frame`'s buffers when they have the right size, instead of into fresh
/// zero-filled allocations, so rendering frame after frame (an animation,
/// the CLI's `--frames`) does not pay a page-faulting 8 MB allocation and
/// its zero fill per 1080p frame. Every pixel is still written by the new
/// frame (the draw call writes each tile whole, background included), so
/// the result is exactly [`render`]'s, whatever `frame` held before (any
/// [`Frame`], e.g. [`Frame::default`] or one of another size, will do).
pub fn render_into(scene: &Scene, options: &RenderOptions, frame: &mut Frame) {
    let reused = Reused::take(frame);
    *frame = render_with(
        scene,
        &options.clamped(),
        false,
        NormalInterpolation::Renormalize,
        Interpolation::Perspective,
        reused,
    );
}

/// [`render_linear`] into an existing `frame`, reusing its memory like
/// [`render_into`]: exactly [`render_linear`]'s result.
pub fn render_linear_into(scene: &Scene, options: &RenderOptions, frame: &mut Frame) {
    let reused = Reused::take(frame);
    *frame = render_with(
        scene,
        &options.clamped(),
        true,
        NormalInterpolation::Renormalize,
        Interpolation::Perspective,
        reused,
    );
}

/// The buffers of a previous [`Frame`], for [`render_into`]: their contents
/// are never read, only their memory is reused.
#[derive(Default)]
struct Reused {
    pixels: Vec<[u8; 4]>,
    linear: Option<Buffer2d<Vec3>>,
}

impl Reused {
    fn take(frame: &mut Frame) -> Reused {
        Reused {
            pixels: std::mem::take(&mut frame.pixels),
            linear: frame.linear.take(),
        }
    }
}

/// The camera a frame of `scene` uses at this aspect ratio: the scene's own,
/// or one fitted to its bounds.
#[must_use]
pub fn scene_camera(scene: &Scene, aspect: f32) -> Camera {
    scene.camera.unwrap_or_else(|| {
        let (min, max) = scene
            .bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        Camera::fit(Aabb { min, max }, aspect)
    })
}

/// Deliberately broken variants of the strategies, for measuring what the
/// correct ones buy (`cargo xtask chart`, the failure-mode catalogue). Never
/// use them for pictures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Variant {
    /// The strategies as documented.
    #[default]
    Standard,
    /// Phong without renormalising the interpolated normal (|n| < 1 inside
    /// triangles dims and shrinks highlights).
    PhongUnnormalized,
    /// Gouraud with affine (screen-space, not perspective-correct)
    /// interpolation of the vertex colours.
    AffineInterpolation,
}

/// Renders one frame like [`render`], with one of the deliberately broken
/// [`Variant`]s. `Variant::Standard` gives exactly [`render`]'s bytes.
#[must_use]
pub fn render_variant(scene: &Scene, options: &RenderOptions, variant: Variant) -> Frame {
    let normals = match variant {
        Variant::PhongUnnormalized => NormalInterpolation::Raw,
        _ => NormalInterpolation::Renormalize,
    };
    let interpolation = match variant {
        Variant::AffineInterpolation => Interpolation::NoPerspective,
        _ => Interpolation::Perspective,
    };
    render_with(
        scene,
        &options.clamped(),
        false,
        normals,
        interpolation,
        Reused::default(),
    )
}

/// Whether Phong renormalises the interpolated normal (always, outside
/// [`Variant::PhongUnnormalized`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum NormalInterpolation {
    Renormalize,
    Raw,
}

pub(crate) fn render_impl(
    scene: &Scene,
    options: &RenderOptions,
    force_linear: bool,
    normals: NormalInterpolation,
) -> Frame {
    render_with(
        scene,
        options,
        force_linear,
        normals,
        Interpolation::Perspective,
        Reused::default(),
    )
}

fn render_with(
    scene: &Scene,
    options: &RenderOptions,
    force_linear: bool,
    normals: NormalInterpolation,
    interpolation: Interpolation,
    reused: Reused,
) -> Frame {
    crate::encode::warm_up();
    let mut timings = StageTimings::default();
    let ssaa = options.ssaa;
    let (width, height) = (options.width, options.height);
    let camera = scene_camera(scene, width as f32 / height as f32);

    let start = Instant::now();
    let aspect = width as f32 / height as f32;
    let triangles = scene.objects.iter().map(|o| o.mesh.triangle_count()).sum();
    let target_pixels = (width * ssaa) as usize * (height * ssaa) as usize;
    let geometry = match options.method {
        // Gouraud computes its vertices in one fused pass.
        Method::Gouraud => Geometry::sources(scene, &camera, aspect),
        // Deferred flat reads clip positions, forward flat its own vertices.
        Method::Flat if tiny_triangles(triangles, target_pixels) => {
            Geometry::build(scene, &camera, aspect)
        }
        Method::Flat => Geometry::for_flat(scene, &camera, aspect),
        Method::Phong | Method::Adaptive => Geometry::build(scene, &camera, aspect),
    };
    timings.vertex_ms = ms_since(start);

    let context = ShadeContext {
        geometry: &geometry,
        lights: &scene.lights,
        specular: options.specular,
        eye: camera.eye,
        two_sided: options.two_sided,
        flat_normal: options.flat_normal,
        normals,
        tolerance_codes: options.tolerance_codes,
        encoding: options.encoding,
    };
    let mut adaptive_counts = None;
    let rasterizer = Rasterizer::new(RasterConfig {
        cull: options.cull,
        interpolation,
        ..RasterConfig::default()
    });
    let background = options.background.clamp(Vec3::ZERO, Vec3::ONE);

    if ssaa == 1 && !force_linear {
        let sink = Encoded(options.encoding);
        let target = context.draw(
            &rasterizer,
            options.method,
            &sink,
            background,
            Encoded::target(width, height, reused.pixels),
            &mut timings,
            &mut adaptive_counts,
        );
        return Frame {
            width,
            height,
            pixels: target.into_vec(),
            encoding: options.encoding,
            linear: None,
            timings,
            adaptive_counts,
        };
    }

    let sink = LinearSink;
    let big_target = match reused.linear {
        Some(linear) if ssaa == 1 => LinearSink::target(width, height, linear.into_vec()),
        _ => LinearSink::target(width * ssaa, height * ssaa, Vec::new()),
    };
    let big = context.draw(
        &rasterizer,
        options.method,
        &sink,
        background,
        big_target,
        &mut timings,
        &mut adaptive_counts,
    );
    let start = Instant::now();
    let linear = if ssaa == 1 {
        big
    } else {
        resolve_box(&big, ssaa)
    };
    timings.resolve_ms = if ssaa == 1 { 0.0 } else { ms_since(start) };
    let start = Instant::now();
    let mut pixels = reused.pixels;
    encode_frame_into(&linear, options.encoding, &mut pixels);
    timings.encode_ms = ms_since(start);
    Frame {
        width,
        height,
        pixels,
        encoding: options.encoding,
        linear: Some(linear),
        timings,
        adaptive_counts,
    }
}

pub(crate) fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// Box-filters a linear frame `k` times larger than the result.
pub(crate) fn resolve_box(big: &Buffer2d<Vec3>, k: u32) -> Buffer2d<Vec3> {
    let (width, height) = (big.width() / k, big.height() / k);
    let k = k as usize;
    let big_width = big.width() as usize;
    let src = big.as_slice();
    let scale = 1.0 / (k * k) as f32;
    let mut out = Buffer2d::new(width, height, Vec3::ZERO);
    out.as_mut_slice()
        .par_chunks_mut(width.max(1) as usize)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let mut sum = Vec3::ZERO;
                for sy in 0..k {
                    let base = (y * k + sy) * big_width + x * k;
                    for sample in &src[base..base + k] {
                        sum += *sample;
                    }
                }
                *px = sum * scale;
            }
        });
    out
}

/// Encodes a linear frame to opaque RGBA8, in parallel by rows.
#[must_use]
pub fn encode_frame(linear: &Buffer2d<Vec3>, encoding: Encoding) -> Vec<[u8; 4]> {
    let mut out = Vec::new();
    encode_frame_into(linear, encoding, &mut out);
    out
}

/// [`encode_frame`] into `out` (resized to the frame; its old contents are
/// overwritten, its memory reused).
fn encode_frame_into(linear: &Buffer2d<Vec3>, encoding: Encoding, out: &mut Vec<[u8; 4]>) {
    let len = linear.as_slice().len();
    if out.len() != len {
        *out = vec![[0u8; 4]; len];
    }
    out.par_chunks_mut(linear.width().max(1) as usize)
        .zip(linear.as_slice().par_chunks(linear.width().max(1) as usize))
        .for_each(|(dst, src)| {
            for (d, s) in dst.iter_mut().zip(src) {
                *d = encoding.encode_rgba8(*s);
            }
        });
}

/// How the fragment stage turns a clamped linear colour into a pixel, and
/// how flat shading caches a face's pixel.
pub(crate) trait PixelSink: Sync {
    type Pixel: Copy + Send + Sync;
    type Cell: Send + Sync;
    fn pixel(&self, color: Vec3) -> Self::Pixel;
    /// [`pixel`](Self::pixel) of four colours in lanes; the same pixels.
    #[inline(always)]
    fn pixels_x4(&self, rgb: Vec3x4) -> [Self::Pixel; 4] {
        rgb.to_array().map(|c| self.pixel(c))
    }
    fn new_cell() -> Self::Cell;
    /// A `width` × `height` target whose contents the draw call overwrites
    /// (every pixel: each tile is written whole): `reuse`'s memory when it
    /// has that many pixels (its contents are never read), otherwise a
    /// fresh allocation.
    fn target(width: u32, height: u32, reuse: Vec<Self::Pixel>) -> Buffer2d<Self::Pixel>;
    fn cached(&self, cell: &Self::Cell, color: impl FnOnce() -> Vec3) -> Self::Pixel;
}

/// Straight to 8 bits: the face cache holds the packed RGBA8 pixel, which is
/// never 0 because alpha is 255.
struct Encoded(Encoding);

impl PixelSink for Encoded {
    type Pixel = [u8; 4];
    type Cell = AtomicU32;

    #[inline(always)]
    fn pixel(&self, color: Vec3) -> [u8; 4] {
        self.0.encode_rgba8(color)
    }

    #[inline(always)]
    fn pixels_x4(&self, rgb: Vec3x4) -> [[u8; 4]; 4] {
        self.0.encode_rgba8_x4(rgb.x, rgb.y, rgb.z)
    }

    fn new_cell() -> AtomicU32 {
        AtomicU32::new(0)
    }

    fn target(width: u32, height: u32, reuse: Vec<[u8; 4]>) -> Buffer2d<[u8; 4]> {
        // A fresh target comes from a zeroed allocation (no write pass).
        Buffer2d::from_vec(width, height, reuse).unwrap_or_else(|| {
            let pixels = vec![[0u8; 4]; width as usize * height as usize];
            Buffer2d::from_vec(width, height, pixels)
                .unwrap_or_else(|| Buffer2d::new(width, height, [0; 4]))
        })
    }

    #[inline(always)]
    fn cached(&self, cell: &AtomicU32, color: impl FnOnce() -> Vec3) -> [u8; 4] {
        let packed = cell.load(Ordering::Relaxed);
        if packed != 0 {
            return packed.to_le_bytes();
        }
        // Two threads may both compute a face's colour the first time; the
        // value is a pure function of the face, so both store the same bits.
        let pixel = self.pixel(color());
        cell.store(u32::from_le_bytes(pixel), Ordering::Relaxed);
        pixel
    }
}

/// Gouraud's one-sided fragment stage: the interpolated colour, encoded. A
/// named type (not a closure) so that the call inlines into the
/// rasterizer's per-sample loop.
struct GouraudShader<'s, S>(&'s S);

impl<S: PixelSink> FragmentShader<Vec3, S::Pixel> for GouraudShader<'_, S> {
    /// Never discards; the pixel is a function of the fragment.
    const ORDER_FREE: bool = true;

    #[inline(always)]
    fn shade(&self, fragment: &Fragment<Vec3>) -> Option<S::Pixel> {
        Some(self.0.pixel(fragment.varying))
    }

    /// Eight lanes at once, four per [`Vec4`]: the colour interpolated
    /// channel by channel (the operations of `Vec3::weighted_sum`, in the
    /// same order, so the same bits as [`shade`](Self::shade)), then encoded
    /// four pixels at a time.
    #[inline(always)]
    fn shade_row(&self, row: &FragmentRow<Vec3>, out: &mut [S::Pixel]) -> u8 {
        let Some((v, w)) = row.interpolation() else {
            let pixel = self.0.pixel(row.varying(0));
            return store_lanes(row.mask, &[pixel; ROW_LANES], out);
        };
        store_lanes(row.mask, &gouraud_row(self.0, v, w), out)
    }
}

/// Whether flat and Gouraud draw deferred (visibility, then one colour per
/// visible pixel) rather than forward: when triangles are tiny (on average
/// at most 4 target pixels each). Then the forward pass's per-primitive
/// fragment set-up (weights for every triangle in every tile it touches)
/// costs more than the visibility pass plus weights for the winners only;
/// with larger triangles the visibility pass and resolve cost more than
/// interpolating the overdrawn fragments. Measured on the anchor spheres at
/// 1920×1080, 2 threads (median ms, forward → deferred), Gouraud: 528
/// triangles 4.3 → 5.1, 80k 13.8 → 14.9, 1M 51 → 46. Both give the same
/// bytes (tested).
fn tiny_triangles(triangles: usize, target_pixels: usize) -> bool {
    triangles.saturating_mul(4) >= target_pixels
}

/// Gouraud through the rasterizer's deferred mode: each visible pixel's
/// vertex colours weighted by its perspective-correct barycentrics (the
/// operations of `Vec3::weighted_sum`, as the forward fragment stage, so the
/// same bits), rows of one primitive four lanes per operation.
struct GouraudResolve<'a, S> {
    colors: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    sink: &'a S,
}

impl<S: PixelSink> GouraudResolve<'_, S> {
    #[inline(always)]
    fn vertex_colors(&self, triangle: u32) -> [Vec3; 3] {
        self.triangles[triangle as usize].map(|i| self.colors[i as usize])
    }
}

impl<S: PixelSink> Resolve<S::Pixel> for GouraudResolve<'_, S> {
    #[inline(always)]
    fn reads_depth(&self) -> bool {
        false
    }

    #[inline(always)]
    fn resolve(&self, _x: u32, _y: u32, visible: &Visible) -> S::Pixel {
        let colors = self.vertex_colors(visible.triangle);
        self.sink
            .pixel(Vec3::weighted_sum(colors, visible.barycentric.to_array()))
    }

    #[inline(always)]
    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [S::Pixel]) {
        if row.one_triangle {
            let colors = self.vertex_colors(row.triangle[0]);
            store_lanes(
                row.mask,
                &gouraud_row(self.sink, &colors, &row.barycentric),
                out,
            );
            return;
        }
        for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
            if row.mask & (1 << k) != 0 {
                *slot = self.resolve(x + k as u32, y, &row.visible(k));
            }
        }
    }
}

/// Gouraud's two-sided fragment stage: the vertices carry the front and the
/// back colour, and each triangle interpolates the one of its facing. Rows
/// pick the side once and interpolate only its three channels (the
/// per-fragment path gets both interpolated from the rasterizer: the same
/// operations per channel, so the same bits).
struct TwoSidedGouraudShader<'s, S>(&'s S);

impl<S: PixelSink> FragmentShader<(Vec3, Vec3), S::Pixel> for TwoSidedGouraudShader<'_, S> {
    /// Never discards; the pixel is a function of the fragment.
    const ORDER_FREE: bool = true;

    #[inline(always)]
    fn shade(&self, fragment: &Fragment<(Vec3, Vec3)>) -> Option<S::Pixel> {
        let (front, back) = fragment.varying;
        Some(
            self.0
                .pixel(if fragment.front_facing { front } else { back }),
        )
    }

    #[inline(always)]
    fn shade_row(&self, row: &FragmentRow<(Vec3, Vec3)>, out: &mut [S::Pixel]) -> u8 {
        let Some((v, w)) = row.interpolation() else {
            let (front, back) = row.varying(0);
            let pixel = self.0.pixel(if row.front_facing { front } else { back });
            return store_lanes(row.mask, &[pixel; ROW_LANES], out);
        };
        let side = |(front, back): (Vec3, Vec3)| if row.front_facing { front } else { back };
        let v = [side(v[0]), side(v[1]), side(v[2])];
        store_lanes(row.mask, &gouraud_row(self.0, &v, w), out)
    }
}

/// Gouraud's colour at four pixels of one triangle: the vertex `colors`
/// weighted by `weights[i]` (vertex `i`'s barycentric per lane),
/// `Vec3::weighted_sum` per lane, channel by channel (the same operations in
/// the same order, so the same bits as the per-pixel path).
#[inline(always)]
pub(crate) fn gouraud_x4(v: &[Vec3; 3], [w0, w1, w2]: [Vec4; 3]) -> Vec3x4 {
    Vec3x4 {
        x: Vec4::splat(v[0].x) * w0 + Vec4::splat(v[1].x) * w1 + Vec4::splat(v[2].x) * w2,
        y: Vec4::splat(v[0].y) * w0 + Vec4::splat(v[1].y) * w1 + Vec4::splat(v[2].y) * w2,
        z: Vec4::splat(v[0].z) * w0 + Vec4::splat(v[1].z) * w1 + Vec4::splat(v[2].z) * w2,
    }
}

/// A Gouraud row of eight lanes, encoded four at a time (explicit calls:
/// closures such as `array::map` do not always inline).
#[inline(always)]
fn gouraud_row<S: PixelSink>(sink: &S, v: &[Vec3; 3], w: &RowWeights) -> [S::Pixel; ROW_LANES] {
    let lo = sink.pixels_x4(gouraud_x4(v, [w[0][0], w[1][0], w[2][0]]));
    let hi = sink.pixels_x4(gouraud_x4(v, [w[0][1], w[1][1], w[2][1]]));
    let mut pixels = [lo[0]; ROW_LANES];
    pixels[..4].copy_from_slice(&lo);
    pixels[4..].copy_from_slice(&hi);
    pixels
}

/// Writes `pixels[k]` to `out[k]` for the lanes in `mask`; returns `mask`.
#[inline(always)]
fn store_lanes<P: Copy>(mask: u8, pixels: &[P; ROW_LANES], out: &mut [P]) -> u8 {
    if mask == 0xff && out.len() >= ROW_LANES {
        out[..ROW_LANES].copy_from_slice(pixels);
    } else {
        for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
            if mask & (1 << k) != 0 {
                *slot = pixels[k];
            }
        }
    }
    mask
}

/// Flat's fragment stage: the face's cached pixel (lit on first use). A
/// named type so that the call inlines into the per-sample loop.
struct FlatShader<'a, 'g, 'x, S: PixelSink> {
    context: &'a ShadeContext<'g, 'x>,
    sink: &'a S,
    /// One cell per face and side (`sides` = 2 when two-sided).
    cells: &'a [S::Cell],
    sides: usize,
}

impl<S: PixelSink> FragmentShader<(), S::Pixel> for FlatShader<'_, '_, '_, S> {
    /// Never discards; the pixel is a function of the fragment (its face
    /// and side).
    const ORDER_FREE: bool = true;

    #[inline(always)]
    fn shade(&self, fragment: &Fragment<()>) -> Option<S::Pixel> {
        let back = self.context.two_sided && !fragment.front_facing;
        let cell = &self.cells[fragment.triangle as usize * self.sides + usize::from(back)];
        Some(
            self.sink
                .cached(cell, || self.context.face_color(fragment.triangle, back)),
        )
    }

    /// Asks for the face's pixel once per primitive and tile.
    const PRIMITIVE_PIXEL: bool = true;

    /// The face's pixel: what [`shade`](Self::shade) gives every fragment of
    /// the triangle with that facing, so the rasterizer stores it without
    /// a look-up per row.
    #[inline(always)]
    fn primitive_pixel(&self, triangle: u32, front_facing: bool) -> Option<S::Pixel> {
        let back = self.context.two_sided && !front_facing;
        let cell = &self.cells[triangle as usize * self.sides + usize::from(back)];
        Some(
            self.sink
                .cached(cell, || self.context.face_color(triangle, back)),
        )
    }

    /// One face, one pixel: looked up once for the whole row.
    #[inline(always)]
    fn shade_row(&self, row: &FragmentRow<()>, out: &mut [S::Pixel]) -> u8 {
        let back = self.context.two_sided && !row.front_facing;
        let cell = &self.cells[row.triangle as usize * self.sides + usize::from(back)];
        let pixel = self
            .sink
            .cached(cell, || self.context.face_color(row.triangle, back));
        store_lanes(row.mask, &[pixel; ROW_LANES], out)
    }
}

/// Flat through the deferred mode (tiny triangles), one colour per visible
/// primitive ([`Rasterizer::draw_deferred_per_primitive`]): each tile's
/// winning faces lit four at a time with [`shade_x4`] (lane `k` is `shade`
/// of face `k` bit for bit, so each colour is
/// [`face_color`](ShadeContext::face_color)'s) and encoded four at a time.
/// No per-face cache: a face is lit once per tile it shows in, and faces
/// that win no pixel are never lit.
struct FlatFaces<'a, 'g, 'x, S> {
    context: &'a ShadeContext<'g, 'x>,
    sink: &'a S,
}

impl<S: PixelSink> PrimitiveResolve<S::Pixel> for FlatFaces<'_, '_, '_, S> {
    #[inline(always)]
    fn resolve_primitives(&self, winners: &[Winner], out: &mut [S::Pixel]) {
        let context = self.context;
        let g = context.geometry;
        let back = |w: &Winner| context.two_sided && !w.front_facing;
        for (group, out) in winners.chunks(4).zip(out.chunks_mut(4)) {
            let material = g.material_of_triangle(group[0].triangle);
            if !g.share_material(group.iter().map(|w| w.triangle), material) {
                for (slot, w) in out.iter_mut().zip(group) {
                    *slot = self.sink.pixel(context.face_color(w.triangle, back(w)));
                }
                continue;
            }
            // Short groups repeat their last face (lanes are independent).
            let mut centroid = [Vec3::ZERO; 4];
            let mut normal = [Vec3::ZERO; 4];
            for k in 0..4 {
                let w = &group[k.min(group.len() - 1)];
                (centroid[k], normal[k]) = context.face_point(w.triangle, back(w));
            }
            let lit = context.lit_x4(material, centroid, normal);
            let pixels = self.sink.pixels_x4(Vec3x4::from_array(lit));
            out.copy_from_slice(&pixels[..out.len()]);
        }
    }
}

/// Phong's resolve stage: every visible pixel lit once, four per
/// [`shade_x4`] call.
pub(crate) struct PhongResolve<'a, 'g, 'x, S> {
    pub(crate) context: &'a ShadeContext<'g, 'x>,
    pub(crate) sink: &'a S,
}

impl<S: PixelSink> Resolve<S::Pixel> for PhongResolve<'_, '_, '_, S> {
    #[inline(always)]
    fn resolve(&self, _x: u32, _y: u32, visible: &Visible) -> S::Pixel {
        self.sink.pixel(self.context.pixel_color(visible))
    }

    /// Lighting needs no depth.
    #[inline(always)]
    fn reads_depth(&self) -> bool {
        false
    }

    /// Four pixels of one material: one [`shade_x4`], encoded four at a
    /// time. The sink clamps (both sinks clamp to [0, 1] first, and clamping
    /// twice is clamping once), so the clamp of
    /// [`lit`](ShadeContext::lit) is not repeated here: the same pixels as
    /// [`resolve`](Self::resolve) lane by lane.
    #[inline(always)]
    fn resolve_x4(&self, x: u32, y: u32, visible: &[Option<Visible>; 4], out: &mut [S::Pixel]) {
        let Some(quad) = Quad::from_visible(visible, self.context.two_sided) else {
            return;
        };
        let mask = visible
            .iter()
            .enumerate()
            .fold(0u8, |m, (k, v)| m | (u8::from(v.is_some()) << k));
        self.resolve_quad(x, y, &quad, mask, |k| visible[k], out);
    }

    /// The rasterizer's eight-pixel runs, straight from their lanes: each
    /// half with a covered pixel as a [`Quad`] (no [`Visible`] per pixel),
    /// the same pixels as [`resolve_x4`](Self::resolve_x4) of that half.
    #[inline(always)]
    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [S::Pixel]) {
        let two_sided = self.context.two_sided;
        if row.mask & 0xf != 0
            && row.mask >> 4 != 0
            && let Some(out) = out.get_mut(..ROW_LANES)
        {
            // Both halves covered: one eight-lane evaluation when they share
            // a material (always, on one triangle).
            let lit = if row.one_triangle {
                Some(self.context.shade_one_triangle_x8(row))
            } else {
                let quads = [
                    Quad::from_row(row, 0, two_sided),
                    Quad::from_row(row, 1, two_sided),
                ];
                self.context.shade_lanes_x8(&quads)
            };
            if let Some(lit) = lit {
                for (h, lit) in lit.into_iter().enumerate() {
                    let pixels = self.sink.pixels_x4(lit);
                    let out = &mut out[4 * h..4 * h + 4];
                    if row.mask == 0xff {
                        out.copy_from_slice(&pixels);
                        continue;
                    }
                    for (j, slot) in out.iter_mut().enumerate() {
                        if row.mask & (1 << (4 * h + j)) != 0 {
                            *slot = pixels[j];
                        }
                    }
                }
                return;
            }
        }
        for h in 0..2 {
            let mask = (row.mask >> (4 * h)) & 0xf;
            if mask == 0 {
                continue;
            }
            let start = 4 * h;
            let end = (start + 4).min(out.len());
            if start >= end {
                break;
            }
            let quad = Quad::from_row(row, h, self.context.two_sided);
            self.resolve_quad(
                x + start as u32,
                y,
                &quad,
                mask,
                |k| (mask & (1 << k) != 0).then(|| row.visible(start + k)),
                &mut out[start..end],
            );
        }
    }
}

impl<S: PixelSink> PhongResolve<'_, '_, '_, S> {
    /// The covered lanes (`mask`) of `quad` into `out`: one [`shade_x4`]
    /// when they share a material, else [`resolve`](Resolve::resolve) per
    /// lane of `visible(k)`.
    #[inline(always)]
    fn resolve_quad(
        &self,
        x: u32,
        y: u32,
        quad: &Quad,
        mask: u8,
        visible: impl Fn(usize) -> Option<Visible>,
        out: &mut [S::Pixel],
    ) {
        let Some(lit) = self.context.shade_lanes_x4(quad) else {
            for (k, slot) in out.iter_mut().enumerate().take(4) {
                if let Some(v) = visible(k) {
                    *slot = self.resolve(x + k as u32, y, &v);
                }
            }
            return;
        };
        let pixels = self.sink.pixels_x4(lit);
        for (k, slot) in out.iter_mut().enumerate().take(4) {
            if mask & (1 << k) != 0 {
                *slot = pixels[k];
            }
        }
    }
}

/// `a·w₀ + b·w₁ + c·w₂` per lane of a vertex attribute over each lane's own
/// triangle (`triangles[k]`), with the vertices transposed into lanes in
/// registers (no scalar stores read back as vectors): per lane the
/// operations of `Vec3` code, so the same bits.
#[inline(always)]
fn blend_gathered(attribute: &[Vec3], triangles: &[[u32; 3]; 4], weights: &[Vec4; 3]) -> Vec3x4 {
    let vertex = |i: usize| {
        Vec3x4::from_array([
            attribute[triangles[0][i] as usize],
            attribute[triangles[1][i] as usize],
            attribute[triangles[2][i] as usize],
            attribute[triangles[3][i] as usize],
        ])
    };
    let (a, b, c) = (vertex(0), vertex(1), vertex(2));
    let [w0, w1, w2] = *weights;
    Vec3x4 {
        x: a.x * w0 + b.x * w1 + c.x * w2,
        y: a.y * w0 + b.y * w1 + c.y * w2,
        z: a.z * w0 + b.z * w1 + c.z * w2,
    }
}

/// Phong's lighting inputs of four pixels in lanes: triangles, barycentrics
/// (`weights[i]`: vertex `i`'s weight per lane) and where the normal is
/// flipped (two-sided, back-facing). Every lane is a real pixel's (lanes
/// without one repeat another lane).
#[derive(Clone, Copy, Debug)]
struct Quad {
    triangle: [u32; 4],
    weights: [Vec4; 3],
    back: BVec4A,
    /// Every lane has the same triangle.
    one_triangle: bool,
}

impl Quad {
    /// Four `Visible`s (`None` lanes repeat the first `Some` one), or `None`
    /// when no lane is visible.
    #[inline(always)]
    fn from_visible(visible: &[Option<Visible>; 4], two_sided: bool) -> Option<Quad> {
        let first = visible.iter().flatten().next()?;
        let lanes = visible.map(|v| v.unwrap_or(*first));
        let mut weights = [[0.0f32; 4]; 3];
        for (k, v) in lanes.iter().enumerate() {
            weights[0][k] = v.barycentric.x;
            weights[1][k] = v.barycentric.y;
            weights[2][k] = v.barycentric.z;
        }
        let triangle = lanes.map(|v| v.triangle);
        Some(Quad {
            triangle,
            weights: weights.map(Vec4::from_array),
            back: BVec4A::from_array(lanes.map(|v| two_sided && !v.front_facing)),
            one_triangle: triangle.iter().all(|&t| t == first.triangle),
        })
    }

    /// Lanes `4h .. 4h + 4` of a row.
    #[inline(always)]
    fn from_row(row: &VisibleRow, h: usize, two_sided: bool) -> Quad {
        let t = &row.triangle[4 * h..4 * h + 4];
        let triangle = [t[0], t[1], t[2], t[3]];
        let front = row.front_facing >> (4 * h);
        Quad {
            triangle,
            weights: [
                row.barycentric[0][h],
                row.barycentric[1][h],
                row.barycentric[2][h],
            ],
            back: BVec4A::new(
                two_sided && front & 1 == 0,
                two_sided && front & 2 == 0,
                two_sided && front & 4 == 0,
                two_sided && front & 8 == 0,
            ),
            one_triangle: row.one_triangle || triangle.iter().all(|&t| t == triangle[0]),
        }
    }
}

/// A triangle's three world positions and normals, each splatted into four
/// lanes (see [`ShadeContext::splat_corners`]).
struct Corners {
    position: [Vec3x4; 3],
    normal: [Vec3x4; 3],
}

/// `Vec3::normalize_or_zero` per lane: the reciprocal of the square root of
/// ((x·x + y·y) + z·z), kept when finite and > 0 (the same operations, so
/// the same bits).
#[inline(always)]
fn normalize_or_zero_x4(n: Vec3x4) -> Vec3x4 {
    let dot = n.x * n.x + n.y * n.y + n.z * n.z;
    let rcp = Vec4::ONE / dot.sqrt();
    let keep = rcp.is_finite_mask() & rcp.cmpgt(Vec4::ZERO);
    Vec3x4 {
        x: Vec4::select(keep, n.x * rcp, Vec4::ZERO),
        y: Vec4::select(keep, n.y * rcp, Vec4::ZERO),
        z: Vec4::select(keep, n.z * rcp, Vec4::ZERO),
    }
}

/// Linear f32 frame.
struct LinearSink;

impl PixelSink for LinearSink {
    type Pixel = Vec3;
    type Cell = OnceLock<Vec3>;

    #[inline]
    fn pixel(&self, color: Vec3) -> Vec3 {
        // Interpolated clamped colours can exceed 1 by an ulp.
        color.clamp(Vec3::ZERO, Vec3::ONE)
    }

    fn new_cell() -> OnceLock<Vec3> {
        OnceLock::new()
    }

    fn target(width: u32, height: u32, reuse: Vec<Vec3>) -> Buffer2d<Vec3> {
        Buffer2d::from_vec(width, height, reuse)
            .unwrap_or_else(|| Buffer2d::new(width, height, Vec3::ZERO))
    }

    #[inline]
    fn cached(&self, cell: &OnceLock<Vec3>, color: impl FnOnce() -> Vec3) -> Vec3 {
        *cell.get_or_init(color)
    }
}

/// Which material each triangle uses.
enum TriangleMaterials {
    /// One object: every triangle uses material 0.
    Single,
    /// Per-triangle index into `Geometry::materials`.
    PerTriangle(Vec<u32>),
}

/// A contiguous run of merged vertices that belong to one object, with
/// where they come from: the object's own arrays and its transform, so that
/// a vertex's world position and normal can be computed where they are
/// needed (Gouraud's fused vertex pass, the materialised arrays) with the
/// same operations everywhere (the same bits).
struct VertexSpan<'a> {
    start: usize,
    end: usize,
    material: u32,
    /// Object-space positions.
    positions: &'a [Vec3],
    /// Object-space unit normals (computed with the default weighting if
    /// the mesh has none).
    normals: Cow<'a, [Vec3]>,
    /// `world_from_object` and the matrix that carries normals, or `None`
    /// when the object is in world space already (then its arrays are used
    /// as they are).
    transform: Option<(Mat4, Mat3)>,
}

impl VertexSpan<'_> {
    /// World position of the span's vertex `local` (counted from `start`).
    #[inline(always)]
    fn world_position(&self, local: usize) -> Vec3 {
        let p = self.positions[local];
        match &self.transform {
            Some((m, _)) => m.transform_point3(p),
            None => p,
        }
    }

    /// World positions and unit normals of the span's vertices `local ..
    /// local + lanes` (1 ≤ `lanes` ≤ 4); the spare lanes repeat the last
    /// vertex (lanes are independent).
    #[inline(always)]
    fn world_x4(&self, local: usize, lanes: usize) -> ([Vec3; 4], [Vec3; 4]) {
        let mut position = [Vec3::ZERO; 4];
        let mut normal = [Vec3::ZERO; 4];
        for k in 0..4 {
            let i = local + k.min(lanes - 1);
            position[k] = self.world_position(i);
            normal[k] = self.world_normal(i);
        }
        (position, normal)
    }

    /// World unit normal of the span's vertex `local`.
    #[inline(always)]
    fn world_normal(&self, local: usize) -> Vec3 {
        let n = self.normals[local];
        match &self.transform {
            Some((_, normal_matrix)) => (*normal_matrix * n).normalize_or_zero(),
            None => n,
        }
    }
}

/// All objects merged into one vertex and triangle list, in world space.
///
/// Built by [`Geometry::build`] (Phong, adaptive) the world arrays and
/// clip positions are materialised; by [`Geometry::for_flat`] the world
/// arrays and flat's rasterizer vertices; by [`Geometry::sources`]
/// (Gouraud) none of them: its fused vertex pass
/// ([`Geometry::per_vertex_x4`]) computes what it needs straight into the
/// rasterizer's vertex array.
pub(crate) struct Geometry<'a> {
    /// Clip-space positions (only from [`Geometry::build`]).
    pub(crate) clip: Vec<Vec4>,
    /// World positions (empty from [`Geometry::sources`]).
    pub(crate) world_position: Cow<'a, [Vec3]>,
    /// World unit normals (empty from [`Geometry::sources`]).
    pub(crate) world_normal: Cow<'a, [Vec3]>,
    pub(crate) triangles: Cow<'a, [[u32; 3]]>,
    triangle_materials: TriangleMaterials,
    spans: Vec<VertexSpan<'a>>,
    pub(crate) materials: Vec<Material>,
    clip_from_world: Mat4,
    vertex_count: usize,
    /// Flat's rasterizer vertices (from [`Geometry::for_flat`]; empty
    /// otherwise).
    flat_vertices: Vec<ClipVertex<()>>,
}

/// The matrix that carries normals: the inverse transpose of the upper 3×3,
/// or the 3×3 itself when it is singular (degenerate transforms flatten the
/// object anyway).
pub(crate) fn normal_from_object(world_from_object: Mat4) -> Mat3 {
    let m = Mat3::from_mat4(world_from_object);
    let det = m.determinant();
    if det.is_finite() && det.abs() > f32::MIN_POSITIVE {
        m.inverse().transpose()
    } else {
        m
    }
}

impl<'a> Geometry<'a> {
    /// The merged geometry with its world arrays and clip positions
    /// materialised (what Phong's and adaptive's per-pixel stages read).
    fn build(scene: &'a Scene, camera: &Camera, aspect: f32) -> Geometry<'a> {
        let mut g = Geometry::sources(scene, camera, aspect);
        g.clip = g.materialise(|clip| clip);
        g
    }

    /// The merged geometry for flat: the world arrays materialised (the
    /// face colours read them) and, instead of `clip`, the clip positions
    /// straight as the rasterizer's vertices (`flat_vertices`).
    fn for_flat(scene: &'a Scene, camera: &Camera, aspect: f32) -> Geometry<'a> {
        let mut g = Geometry::sources(scene, camera, aspect);
        g.flat_vertices = g.materialise(|position| ClipVertex {
            position,
            varying: (),
        });
        g
    }

    /// Fills `world_position` and `world_normal` and returns `vertex(clip
    /// position)` of every vertex: positions and clip positions in one
    /// parallel pass, normals in another (objects in world space borrow
    /// their arrays when there is one object).
    fn materialise<T: Send>(&mut self, vertex: impl Fn(Vec4) -> T + Sync) -> Vec<T> {
        let clip_from_world = self.clip_from_world;
        let vertex = &vertex;
        if let [span] = self.spans.as_slice() {
            let (positions, vertices): (Cow<'a, [Vec3]>, Vec<T>) = match span.transform {
                None => {
                    let vertices = span
                        .positions
                        .par_iter()
                        .with_min_len(VERTEX_CHUNK)
                        .map(|&p| vertex(clip_from_world * p.extend(1.0)))
                        .collect();
                    (Cow::Borrowed(span.positions), vertices)
                }
                Some((m, _)) => {
                    // `unzip_into_vecs`: indexed, written in place.
                    let (mut positions, mut vertices) = (Vec::new(), Vec::new());
                    span.positions
                        .par_iter()
                        .with_min_len(VERTEX_CHUNK)
                        .map(|&p| {
                            let world = m.transform_point3(p);
                            (world, vertex(clip_from_world * world.extend(1.0)))
                        })
                        .unzip_into_vecs(&mut positions, &mut vertices);
                    (Cow::Owned(positions), vertices)
                }
            };
            let normals = match (&span.transform, &span.normals) {
                (None, Cow::Borrowed(n)) => Cow::Borrowed(*n),
                _ => Cow::Owned(span_world_normals(span)),
            };
            self.world_position = positions;
            self.world_normal = normals;
            return vertices;
        }
        let mut positions = Vec::with_capacity(self.vertex_count);
        let mut vertices = Vec::with_capacity(self.vertex_count);
        let mut normals = Vec::with_capacity(self.vertex_count);
        for span in &self.spans {
            let (mut p, mut v) = (Vec::new(), Vec::new());
            (0..span.end - span.start)
                .into_par_iter()
                .with_min_len(VERTEX_CHUNK)
                .map(|i| {
                    let world = span.world_position(i);
                    (world, vertex(clip_from_world * world.extend(1.0)))
                })
                .unzip_into_vecs(&mut p, &mut v);
            positions.extend_from_slice(&p);
            vertices.extend(v);
            normals.extend_from_slice(&span_world_normals(span));
        }
        self.world_position = Cow::Owned(positions);
        self.world_normal = Cow::Owned(normals);
        vertices
    }

    /// The merged triangle list, materials and per-object sources, without
    /// the per-vertex arrays (`clip`, `world_position` and `world_normal`
    /// are empty): what flat and Gouraud start from.
    fn sources(scene: &'a Scene, camera: &Camera, aspect: f32) -> Geometry<'a> {
        let clip_from_world = camera.clip_from_world(aspect);
        let objects = &scene.objects;
        let materials: Vec<Material> = objects.iter().map(|o| o.material).collect();
        let mut spans = Vec::with_capacity(objects.len());
        let mut start = 0;
        for (index, object) in objects.iter().enumerate() {
            let mesh = &object.mesh;
            let m = object.world_from_object;
            let end = start + mesh.vertex_count();
            spans.push(VertexSpan {
                start,
                end,
                material: index as u32,
                positions: mesh.positions(),
                normals: match mesh.normals() {
                    Some(n) => Cow::Borrowed(n),
                    None => Cow::Owned(mesh.vertex_normals(Weighting::default())),
                },
                transform: (m != Mat4::IDENTITY).then(|| (m, normal_from_object(m))),
            });
            start = end;
        }
        let flipped =
            |object: &crate::Object| Mat3::from_mat4(object.world_from_object).determinant() < 0.0;
        // One object: its triangles are borrowed unless mirrored.
        let (triangles, triangle_materials) = if let [object] = objects.as_slice() {
            let indices = object.mesh.indices();
            let triangles = if flipped(object) {
                Cow::Owned(
                    indices
                        .par_iter()
                        .with_min_len(VERTEX_CHUNK)
                        .map(|&[a, b, c]| [a, c, b])
                        .collect(),
                )
            } else {
                Cow::Borrowed(indices)
            };
            (triangles, TriangleMaterials::Single)
        } else {
            let triangle_total: usize = objects.iter().map(|o| o.mesh.triangle_count()).sum();
            let mut triangles = Vec::with_capacity(triangle_total);
            let mut triangle_material = Vec::with_capacity(triangle_total);
            for ((index, object), span) in objects.iter().enumerate().zip(&spans) {
                let offset = span.start as u32;
                let flip = flipped(object);
                triangles.par_extend(
                    object
                        .mesh
                        .indices()
                        .par_iter()
                        .with_min_len(VERTEX_CHUNK)
                        .map(move |&[a, b, c]| {
                            if flip {
                                [a + offset, c + offset, b + offset]
                            } else {
                                [a + offset, b + offset, c + offset]
                            }
                        }),
                );
                triangle_material.extend(std::iter::repeat_n(
                    index as u32,
                    object.mesh.triangle_count(),
                ));
            }
            (
                Cow::Owned(triangles),
                TriangleMaterials::PerTriangle(triangle_material),
            )
        };
        Geometry {
            clip: Vec::new(),
            world_position: Cow::Borrowed(&[]),
            world_normal: Cow::Borrowed(&[]),
            triangles,
            triangle_materials,
            spans,
            materials,
            clip_from_world,
            vertex_count: start,
            flat_vertices: Vec::new(),
        }
    }

    /// Whether every one of `triangles` has `material` (the very one: by
    /// address, as [`Self::material_of_triangle`] hands them out).
    #[inline(always)]
    fn share_material(
        &self,
        triangles: impl IntoIterator<Item = u32>,
        material: &Material,
    ) -> bool {
        match self.triangle_materials {
            TriangleMaterials::Single => true,
            TriangleMaterials::PerTriangle(_) => triangles
                .into_iter()
                .all(|t| std::ptr::eq(self.material_of_triangle(t), material)),
        }
    }

    #[inline]
    pub(crate) fn material_of_triangle(&self, triangle: u32) -> &Material {
        match &self.triangle_materials {
            TriangleMaterials::Single => &self.materials[0],
            TriangleMaterials::PerTriangle(index) => {
                &self.materials[index[triangle as usize] as usize]
            }
        }
    }

    /// Clip-space position of a world position.
    #[inline(always)]
    fn clip_of(&self, world: Vec3) -> Vec4 {
        self.clip_from_world * world.extend(1.0)
    }

    /// One value per merged vertex, in parallel, four vertices per call of
    /// `quad(span, local, lanes)`: it returns the values of the span's
    /// vertices `local .. local + lanes` (`lanes` ≤ 4) in its first `lanes`
    /// entries (the rest are ignored). A group of four that straddles two
    /// objects is split at the boundary. Work items are whole groups, so
    /// the values do not depend on the thread count.
    fn per_vertex_x4<T, F>(&self, quad: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(&VertexSpan<'a>, usize, usize) -> [T; 4] + Sync + Send,
    {
        let out: Vec<[T; 4]> = self.vertex_groups_x4(quad).collect();
        // `[T; 4]` groups to values: the last group may be short.
        let mut flat = out.into_flattened();
        flat.truncate(self.vertex_count);
        flat
    }

    /// [`Self::per_vertex_x4`] for pairs, written straight into two arrays
    /// (no array of pairs to split afterwards).
    fn per_vertex_pairs_x4<A, B, F>(&self, quad: F) -> (Vec<A>, Vec<B>)
    where
        A: Copy + Send + Sync,
        B: Copy + Send + Sync,
        F: Fn(&VertexSpan<'a>, usize, usize) -> [(A, B); 4] + Sync + Send,
    {
        let (mut a, mut b): (Vec<[A; 4]>, Vec<[B; 4]>) = (Vec::new(), Vec::new());
        self.vertex_groups_x4(quad)
            .map(|group| (group.map(|(a, _)| a), group.map(|(_, b)| b)))
            .unzip_into_vecs(&mut a, &mut b);
        let (mut a, mut b) = (a.into_flattened(), b.into_flattened());
        a.truncate(self.vertex_count);
        b.truncate(self.vertex_count);
        (a, b)
    }

    /// The groups of four of [`Self::per_vertex_x4`], in vertex order.
    fn vertex_groups_x4<T, F>(&self, quad: F) -> impl IndexedParallelIterator<Item = [T; 4]>
    where
        T: Copy + Send + Sync,
        F: Fn(&VertexSpan<'a>, usize, usize) -> [T; 4] + Sync + Send,
    {
        let total = self.vertex_count;
        let spans = &self.spans;
        (0..total.div_ceil(4))
            .into_par_iter()
            .with_min_len(VERTEX_CHUNK / 4)
            .map(move |group| {
                let first = group * 4;
                let last = (first + 4).min(total);
                let mut span_index = spans.partition_point(|s| s.end <= first);
                let span = &spans[span_index];
                let mut values = quad(span, first - span.start, span.end.min(last) - first);
                // Straddling groups (rare): the rest from the next spans.
                let mut filled = span.end.min(last) - first;
                while first + filled < last {
                    span_index += 1;
                    let span = &spans[span_index];
                    let lanes = span.end.min(last) - span.start;
                    if lanes > 0 {
                        let more = quad(span, 0, lanes);
                        values[filled..filled + lanes].copy_from_slice(&more[..lanes]);
                    }
                    filled += lanes;
                }
                values
            })
    }
}

/// World-space unit normals of one span (a parallel pass; only for spans
/// with a transform or computed normals).
fn span_world_normals(span: &VertexSpan<'_>) -> Vec<Vec3> {
    (0..span.end - span.start)
        .into_par_iter()
        .with_min_len(VERTEX_CHUNK)
        .map(|i| span.world_normal(i))
        .collect()
}

/// Everything the shading closures need.
pub(crate) struct ShadeContext<'g, 'a> {
    pub(crate) geometry: &'g Geometry<'a>,
    pub(crate) lights: &'g [Light],
    pub(crate) specular: Specular,
    pub(crate) eye: Vec3,
    pub(crate) two_sided: bool,
    pub(crate) flat_normal: FlatNormal,
    pub(crate) normals: NormalInterpolation,
    /// [`Method::Adaptive`]'s budget, in codes of `encoding`.
    pub(crate) tolerance_codes: f32,
    pub(crate) encoding: Encoding,
}

impl ShadeContext<'_, '_> {
    /// The reflection model, clamped to [0, 1] (the display range).
    #[inline(always)]
    pub(crate) fn lit(&self, material: &Material, position: Vec3, normal: Vec3) -> Vec3 {
        shade(
            material,
            self.lights,
            self.specular,
            position,
            normal,
            self.eye,
        )
        .clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// Flat: the face's one colour (back = lit with the flipped normal).
    /// Kept out of line: it runs once per face, not per fragment.
    #[inline(never)]
    pub(crate) fn face_color(&self, triangle: u32, back: bool) -> Vec3 {
        let (centroid, normal) = self.face_point(triangle, back);
        self.lit(
            self.geometry.material_of_triangle(triangle),
            centroid,
            normal,
        )
    }

    /// Flat's lighting inputs of a face: its centroid and its normal
    /// (flipped when `back`).
    #[inline(always)]
    fn face_point(&self, triangle: u32, back: bool) -> (Vec3, Vec3) {
        let g = self.geometry;
        let [a, b, c] = g.triangles[triangle as usize].map(|i| i as usize);
        let (pa, pb, pc) = (
            g.world_position[a],
            g.world_position[b],
            g.world_position[c],
        );
        let normal = match self.flat_normal {
            FlatNormal::VertexMean => {
                (g.world_normal[a] + g.world_normal[b] + g.world_normal[c]).normalize_or_zero()
            }
            FlatNormal::Geometric => (pb - pa).cross(pc - pa).normalize_or_zero(),
        };
        let normal = if back { -normal } else { normal };
        ((pa + pb + pc) / 3.0, normal)
    }

    /// Phong: the interpolated (renormalised) normal lit at the
    /// interpolated position.
    #[inline(always)]
    pub(crate) fn pixel_color(&self, visible: &Visible) -> Vec3 {
        let (position, normal) = self.surface_point(visible);
        self.lit(
            self.geometry.material_of_triangle(visible.triangle),
            position,
            normal,
        )
    }

    /// Phong's lighting inputs at a visible pixel: the interpolated position
    /// and the interpolated (renormalised, two-sided: flipped) normal.
    #[inline(always)]
    fn surface_point(&self, visible: &Visible) -> (Vec3, Vec3) {
        let g = self.geometry;
        let [a, b, c] = g.triangles[visible.triangle as usize].map(|i| i as usize);
        let w = visible.barycentric;
        let position =
            g.world_position[a] * w.x + g.world_position[b] * w.y + g.world_position[c] * w.z;
        let mut normal =
            g.world_normal[a] * w.x + g.world_normal[b] * w.y + g.world_normal[c] * w.z;
        if self.normals == NormalInterpolation::Renormalize {
            normal = normal.normalize_or_zero();
        }
        if self.two_sided && !visible.front_facing {
            normal = -normal;
        }
        (position, normal)
    }

    /// [`surface_point`](Self::surface_point) of four pixels in lanes, with
    /// the same operations in the same order per lane (so the same bits).
    #[inline(always)]
    fn surface_points_x4(&self, quad: &Quad) -> (Vec3x4, Vec3x4) {
        if quad.one_triangle {
            return self.surface_points_x4_one_triangle(quad);
        }
        let g = self.geometry;
        let t = quad.triangle;
        let tris = [
            g.triangles[t[0] as usize],
            g.triangles[t[1] as usize],
            g.triangles[t[2] as usize],
            g.triangles[t[3] as usize],
        ];
        let position = blend_gathered(&g.world_position, &tris, &quad.weights);
        let mut normal = blend_gathered(&g.world_normal, &tris, &quad.weights);
        if self.normals == NormalInterpolation::Renormalize {
            normal = normalize_or_zero_x4(normal);
        }
        if quad.back.any() {
            let flip = quad.back;
            normal = Vec3x4 {
                x: Vec4::select(flip, -normal.x, normal.x),
                y: Vec4::select(flip, -normal.y, normal.y),
                z: Vec4::select(flip, -normal.z, normal.z),
            };
        }
        (position, normal)
    }

    /// [`surface_points_x4`](Self::surface_points_x4) when every lane lies
    /// on one triangle (the common case: most groups of four pixels do):
    /// its three vertices are read once and splatted, so each lane computes
    /// `a·w₀ + b·w₁ + c·w₂` exactly as the general path does (the same
    /// bits), without gathering twelve vertex attributes per pixel.
    #[inline(always)]
    fn surface_points_x4_one_triangle(&self, quad: &Quad) -> (Vec3x4, Vec3x4) {
        let corners = self.splat_corners(quad.triangle[0]);
        self.surface_points_of_corners(&corners, quad.weights, quad.back.any())
    }

    /// [`surface_points_x4_one_triangle`](Self::surface_points_x4_one_triangle)
    /// of both halves of a run whose lanes all lie on one triangle: its
    /// vertices read and splatted once for the eight lanes (a one-triangle
    /// run has one facing in every lane).
    #[inline(always)]
    fn surface_points_x8_one_triangle(&self, row: &VisibleRow) -> ([Vec3x4; 2], [Vec3x4; 2]) {
        let corners = self.splat_corners(row.triangle[0]);
        let back = self.two_sided && row.front_facing & 1 == 0;
        let half = |h: usize| {
            let w = &row.barycentric;
            self.surface_points_of_corners(&corners, [w[0][h], w[1][h], w[2][h]], back)
        };
        let (low, high) = (half(0), half(1));
        ([low.0, high.0], [low.1, high.1])
    }

    /// The world positions and normals of a triangle's three vertices,
    /// each splatted into four lanes.
    #[inline(always)]
    fn splat_corners(&self, triangle: u32) -> Corners {
        let g = self.geometry;
        let [a, b, c] = g.triangles[triangle as usize].map(|i| i as usize);
        Corners {
            position: [a, b, c].map(|i| Vec3x4::splat(g.world_position[i])),
            normal: [a, b, c].map(|i| Vec3x4::splat(g.world_normal[i])),
        }
    }

    /// [`surface_point`](Self::surface_point) of four lanes on the triangle
    /// of `corners` with barycentrics `weights` (`back`: flip the normals).
    #[inline(always)]
    fn surface_points_of_corners(
        &self,
        corners: &Corners,
        [w0, w1, w2]: [Vec4; 3],
        back: bool,
    ) -> (Vec3x4, Vec3x4) {
        let blend = |[a, b, c]: &[Vec3x4; 3]| Vec3x4 {
            x: a.x * w0 + b.x * w1 + c.x * w2,
            y: a.y * w0 + b.y * w1 + c.y * w2,
            z: a.z * w0 + b.z * w1 + c.z * w2,
        };
        let position = blend(&corners.position);
        let mut normal = blend(&corners.normal);
        if self.normals == NormalInterpolation::Renormalize {
            normal = normalize_or_zero_x4(normal);
        }
        if back {
            normal = Vec3x4 {
                x: -normal.x,
                y: -normal.y,
                z: -normal.z,
            };
        }
        (position, normal)
    }

    /// The unclamped [`shade_x4`] of four pixels whose triangles share a
    /// material (lane `k` is what [`lit`](Self::lit) clamps for pixel `k`),
    /// or `None` when they do not share one.
    #[inline(always)]
    fn shade_lanes_x4(&self, quad: &Quad) -> Option<Vec3x4> {
        let g = self.geometry;
        let material = g.material_of_triangle(quad.triangle[0]);
        if !quad.one_triangle && !g.share_material(quad.triangle, material) {
            return None;
        }
        let (position, normal) = self.surface_points_x4(quad);
        Some(shade_x4(
            material,
            self.lights,
            self.specular,
            position,
            normal,
            self.eye,
        ))
    }

    /// [`shade_lanes_x4`](Self::shade_lanes_x4) of two quads through one
    /// [`shade_x8`], or `None` when their lanes do not all share a material
    /// (a run on one triangle goes through
    /// [`shade_one_triangle_x8`](Self::shade_one_triangle_x8)).
    #[inline(always)]
    fn shade_lanes_x8(&self, quads: &[Quad; 2]) -> Option<[Vec3x4; 2]> {
        let g = self.geometry;
        let material = g.material_of_triangle(quads[0].triangle[0]);
        if !g.share_material(quads.iter().flat_map(|q| q.triangle), material) {
            return None;
        }
        let (a, b) = (
            self.surface_points_x4(&quads[0]),
            self.surface_points_x4(&quads[1]),
        );
        Some(shade_x8(
            material,
            self.lights,
            self.specular,
            [a.0, b.0],
            [a.1, b.1],
            self.eye,
        ))
    }

    /// [`shade_lanes_x8`](Self::shade_lanes_x8) of a run whose eight lanes
    /// lie on one triangle (so they share its material).
    #[inline(always)]
    fn shade_one_triangle_x8(&self, row: &VisibleRow) -> [Vec3x4; 2] {
        let (position, normal) = self.surface_points_x8_one_triangle(row);
        shade_x8(
            self.geometry.material_of_triangle(row.triangle[0]),
            self.lights,
            self.specular,
            position,
            normal,
            self.eye,
        )
    }

    /// [`pixel_color`](Self::pixel_color) of up to four pixels, lit four at
    /// a time with [`shade_x4`] when their triangles share a material (lane
    /// by lane otherwise): the same colours bit for bit. `None` lanes give
    /// `Vec3::ZERO`.
    #[inline(always)]
    pub(crate) fn pixel_colors_x4(&self, visible: &[Option<Visible>; 4]) -> [Vec3; 4] {
        let Some(lit) =
            Quad::from_visible(visible, self.two_sided).and_then(|quad| self.shade_lanes_x4(&quad))
        else {
            return visible.map(|v| v.map_or(Vec3::ZERO, |v| self.pixel_color(&v)));
        };
        let lit = lit.to_array();
        let mut out = [Vec3::ZERO; 4];
        for k in 0..4 {
            if visible[k].is_some() {
                out[k] = lit[k].clamp(Vec3::ZERO, Vec3::ONE);
            }
        }
        out
    }

    /// [`lit`](Self::lit) of four vertices of one material, through one
    /// [`shade_x4`]: lane `k` is `shade` of vertex `k` bit for bit, so the
    /// colours are [`lit`](Self::lit)'s.
    #[inline(always)]
    pub(crate) fn lit_x4(
        &self,
        material: &Material,
        position: [Vec3; 4],
        normal: [Vec3; 4],
    ) -> [Vec3; 4] {
        let lit = shade_x4(
            material,
            self.lights,
            self.specular,
            Vec3x4::from_array(position),
            Vec3x4::from_array(normal),
            self.eye,
        )
        .to_array();
        let mut out = [Vec3::ZERO; 4];
        for k in 0..4 {
            out[k] = lit[k].clamp(Vec3::ZERO, Vec3::ONE);
        }
        out
    }

    /// Gouraud's fused vertex pass: every vertex transformed and lit once,
    /// straight into the rasterizer's vertex array (clip position and the
    /// clamped colour `vary(front, back)`; `back` is lit with the flipped
    /// normal only when `two_sided`, else it repeats `front`). One pass
    /// over the object's arrays instead of four over materialised ones.
    fn gouraud_vertices<V: Copy + Send + Sync>(
        &self,
        two_sided: bool,
        vary: impl Fn(Vec3, Vec3) -> V + Sync,
    ) -> Vec<ClipVertex<V>> {
        self.geometry.per_vertex_x4(|span, local, lanes| {
            let (clip, front, back) = self.gouraud_group(span, local, lanes, two_sided);
            let mut out = [ClipVertex {
                position: clip[0],
                varying: vary(front[0], back[0]),
            }; 4];
            for k in 1..4 {
                out[k] = ClipVertex {
                    position: clip[k],
                    varying: vary(front[k], back[k]),
                };
            }
            out
        })
    }

    /// One-sided Gouraud vertices as two arrays, clip positions and
    /// colours (what the deferred draw reads), in one pass.
    fn gouraud_positions_and_colors(&self) -> (Vec<Vec4>, Vec<Vec3>) {
        self.geometry.per_vertex_pairs_x4(|span, local, lanes| {
            let (clip, front, _) = self.gouraud_group(span, local, lanes, false);
            [0, 1, 2, 3].map(|k| (clip[k], front[k]))
        })
    }

    /// Clip positions and front (and, two-sided, back) colours of the span's
    /// vertices `local .. local + lanes`: the fused Gouraud vertex pass.
    fn gouraud_group(
        &self,
        span: &VertexSpan<'_>,
        local: usize,
        lanes: usize,
        two_sided: bool,
    ) -> ([Vec4; 4], [Vec3; 4], [Vec3; 4]) {
        let g = self.geometry;
        let (world, normal) = span.world_x4(local, lanes);
        let material = &g.materials[span.material as usize];
        let front = self.lit_x4(material, world, normal);
        let back = if two_sided {
            self.lit_x4(material, world, normal.map(|n| -n))
        } else {
            front
        };
        (world.map(|w| g.clip_of(w)), front, back)
    }

    fn draw<S: PixelSink>(
        &self,
        rasterizer: &Rasterizer,
        method: Method,
        sink: &S,
        background: Vec3,
        mut target: Buffer2d<S::Pixel>,
        timings: &mut StageTimings,
        adaptive_counts: &mut Option<[u64; 3]>,
    ) -> Buffer2d<S::Pixel> {
        let g = self.geometry;
        let clear = sink.pixel(background);
        if method == Method::Adaptive {
            *adaptive_counts = Some([0; 3]);
        }
        if g.triangles.is_empty() {
            target.as_mut_slice().fill(clear);
            return target;
        }
        // Every draw call writes each tile whole (clearing it to `clear`
        // itself), so the target only needs memory, not a first full-frame
        // write, and a reused target's old contents never show.
        match method {
            Method::Flat if tiny_triangles(g.triangles.len(), target.as_slice().len()) => {
                // Built with clip positions (`Geometry::build`).
                debug_assert_eq!(g.clip.len(), g.vertex_count);
                let start = Instant::now();
                let faces = FlatFaces {
                    context: self,
                    sink,
                };
                rasterizer.draw_deferred_per_primitive(
                    &g.clip,
                    &g.triangles,
                    &faces,
                    clear,
                    &mut target,
                );
                timings.raster_ms += ms_since(start);
            }
            Method::Flat => {
                let start = Instant::now();
                let sides = if self.two_sided { 2 } else { 1 };
                let cells: Vec<S::Cell> = (0..g.triangles.len() * sides)
                    .into_par_iter()
                    .with_min_len(VERTEX_CHUNK)
                    .map(|_| S::new_cell())
                    .collect();
                timings.vertex_ms += ms_since(start);
                let start = Instant::now();
                let shader = FlatShader {
                    context: self,
                    sink,
                    cells: &cells,
                    sides,
                };
                // Built with the world arrays (`Geometry::for_flat`).
                debug_assert_eq!(g.flat_vertices.len(), g.vertex_count);
                rasterizer.draw(&g.flat_vertices, &g.triangles, &shader, clear, &mut target);
                timings.raster_ms += ms_since(start);
            }
            Method::Gouraud => {
                // One fused pass: transform, light and build the vertices.
                let start = Instant::now();
                if self.two_sided {
                    let vertices = self.gouraud_vertices(true, |front, back| (front, back));
                    timings.shade_ms += ms_since(start);
                    let start = Instant::now();
                    let shader = TwoSidedGouraudShader(sink);
                    rasterizer.draw(&vertices, &g.triangles, &shader, clear, &mut target);
                    timings.raster_ms += ms_since(start);
                } else if rasterizer.config().interpolation == Interpolation::Perspective
                    && tiny_triangles(g.triangles.len(), target.as_slice().len())
                {
                    // Deferred: each visible pixel interpolated once; the
                    // visibility pass's barycentrics are the forward pass's
                    // bits, so the same image either way.
                    let (positions, colors) = self.gouraud_positions_and_colors();
                    timings.shade_ms += ms_since(start);
                    let start = Instant::now();
                    let resolve = GouraudResolve {
                        colors: &colors,
                        triangles: &g.triangles,
                        sink,
                    };
                    rasterizer.draw_deferred_x4(
                        &positions,
                        &g.triangles,
                        &resolve,
                        clear,
                        &mut target,
                    );
                    timings.raster_ms += ms_since(start);
                } else {
                    let vertices = self.gouraud_vertices(false, |front, _| front);
                    timings.shade_ms += ms_since(start);
                    let start = Instant::now();
                    let shader = GouraudShader(sink);
                    rasterizer.draw(&vertices, &g.triangles, &shader, clear, &mut target);
                    timings.raster_ms += ms_since(start);
                }
            }
            Method::Phong => {
                let start = Instant::now();
                rasterizer.draw_deferred_x4(
                    &g.clip,
                    &g.triangles,
                    &PhongResolve {
                        context: self,
                        sink,
                    },
                    clear,
                    &mut target,
                );
                timings.raster_ms += ms_since(start);
            }
            Method::Adaptive => {
                self.draw_adaptive(
                    rasterizer,
                    sink,
                    clear,
                    &mut target,
                    timings,
                    adaptive_counts,
                );
            }
        }
        target
    }
}

#[cfg(test)]
mod group_path_tests {
    //! The shaders' row / four-lane overrides against the rasterizer's
    //! per-pixel defaults: the same bytes.

    use super::*;
    use crate::bench_scenes::anchor_lights;
    use crate::{Object, Scene};
    use lucerna_mesh::shapes;
    use lucerna_raster::CullMode;

    /// Hides a stage's group methods, so the rasterizer's defaults call
    /// `shade` / `resolve` pixel by pixel.
    struct PerPixel<'a, T>(&'a T);

    impl<V, P, T: FragmentShader<V, P>> FragmentShader<V, P> for PerPixel<'_, T> {
        fn shade(&self, fragment: &Fragment<V>) -> Option<P> {
            self.0.shade(fragment)
        }
    }

    impl<P, T: Resolve<P>> Resolve<P> for PerPixel<'_, T> {
        fn resolve(&self, x: u32, y: u32, visible: &Visible) -> P {
            self.0.resolve(x, y, visible)
        }
    }

    /// A [`PrimitiveResolve`] from a function of the whole winner list.
    struct Shifted<F>(F);

    impl<P, F: Fn(&[Winner], &mut [P]) + Sync> PrimitiveResolve<P> for Shifted<F> {
        fn resolve_primitives(&self, winners: &[Winner], out: &mut [P]) {
            (self.0)(winners, out);
        }
    }

    /// Two objects (two materials, one mirrored, so per-triangle materials
    /// and mixed-material groups occur), seen with a near plane that cuts
    /// the nearer one (clipped primitives).
    fn scene() -> Scene {
        let material = |kd: Vec3, shininess: f32| {
            Material::new(
                Vec3::splat(0.05),
                kd,
                Vec3::splat(0.6),
                shininess,
                Vec3::ZERO,
            )
            .unwrap()
        };
        Scene {
            objects: vec![
                Object {
                    name: "a".into(),
                    mesh: shapes::uv_sphere(1.0, 24, 12),
                    material: material(Vec3::new(0.7, 0.5, 0.3), 64.0),
                    world_from_object: Mat4::from_translation(Vec3::new(-0.4, 0.0, 0.0)),
                },
                Object {
                    name: "b".into(),
                    mesh: shapes::icosphere(0.8, 3),
                    material: material(Vec3::new(0.2, 0.6, 0.8), 7.5),
                    world_from_object: Mat4::from_translation(Vec3::new(0.7, 0.2, 1.6))
                        * Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
                },
            ],
            lights: anchor_lights(),
            camera: Some(Camera {
                eye: Vec3::new(0.0, 0.0, 3.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                near: 0.9,
                ..Camera::default()
            }),
        }
    }

    fn check<S: PixelSink>(sink: &S, two_sided: bool, cull: CullMode)
    where
        S::Pixel: PartialEq + std::fmt::Debug,
    {
        let scene = scene();
        let (width, height) = (203, 131);
        let camera = scene.camera.unwrap();
        let geometry = Geometry::build(&scene, &camera, width as f32 / height as f32);
        let context = ShadeContext {
            geometry: &geometry,
            lights: &scene.lights,
            specular: Specular::default(),
            eye: camera.eye,
            two_sided,
            flat_normal: FlatNormal::default(),
            normals: NormalInterpolation::Renormalize,
            tolerance_codes: 1.0,
            encoding: Encoding::Linear,
        };
        let rasterizer = Rasterizer::new(RasterConfig {
            cull,
            ..RasterConfig::default()
        });
        let g = &geometry;
        let clear = sink.pixel(Vec3::new(0.1, 0.2, 0.3));
        let pair = |a: Buffer2d<S::Pixel>, b: Buffer2d<S::Pixel>, what: &str| {
            let differ = a
                .as_slice()
                .iter()
                .zip(b.as_slice())
                .filter(|(x, y)| x != y)
                .count();
            assert_eq!(differ, 0, "{what}: {differ} pixels differ");
            assert!(a.as_slice().iter().filter(|&&p| p != clear).count() > 5000);
        };
        let target = || Buffer2d::new(width, height, clear);

        let vertices = context.gouraud_vertices(false, |front, _| front);
        let gouraud = GouraudShader(sink);
        let (mut a, mut b) = (target(), target());
        rasterizer.draw(&vertices, &g.triangles, &gouraud, clear, &mut a);
        rasterizer.draw(&vertices, &g.triangles, &PerPixel(&gouraud), clear, &mut b);
        pair(a, b, "gouraud");

        // Deferred (the path of tiny-triangle scenes): the same pixels as
        // forward; a resolve reading each vertex's neighbour's colour does not.
        let (positions, colors): (Vec<Vec4>, Vec<Vec3>) =
            vertices.iter().map(|v| (v.position, v.varying)).unzip();
        let deferred = |colors: &[Vec3]| {
            let mut out = target();
            let resolve = GouraudResolve {
                colors,
                triangles: &g.triangles,
                sink,
            };
            rasterizer.draw_deferred_x4(&positions, &g.triangles, &resolve, clear, &mut out);
            out
        };
        let mut forward = target();
        rasterizer.draw(&vertices, &g.triangles, &gouraud, clear, &mut forward);
        let mut shifted = colors.clone();
        shifted.rotate_left(1);
        assert_ne!(deferred(&shifted), forward, "a colour mix-up is caught");
        pair(deferred(&colors), forward, "deferred gouraud");

        let vertices = context.gouraud_vertices(true, |front, back| (front, back));
        let gouraud = TwoSidedGouraudShader(sink);
        let (mut a, mut b) = (target(), target());
        rasterizer.draw(&vertices, &g.triangles, &gouraud, clear, &mut a);
        rasterizer.draw(&vertices, &g.triangles, &PerPixel(&gouraud), clear, &mut b);
        if two_sided && cull != CullMode::Back {
            // Back faces show: the two sides differ on screen.
            let (mut c, mut d) = (target(), target());
            let one_sided = GouraudShader(sink);
            let fronts = context.gouraud_vertices(false, |front, _| front);
            rasterizer.draw(&fronts, &g.triangles, &one_sided, clear, &mut c);
            rasterizer.draw(&vertices, &g.triangles, &gouraud, clear, &mut d);
            assert_ne!(c, d, "two-sided Gouraud shows its back colours");
        }
        pair(a, b, "two-sided gouraud");

        let sides = if two_sided { 2 } else { 1 };
        let unit: Vec<ClipVertex<()>> = g
            .clip
            .iter()
            .map(|&position| ClipVertex {
                position,
                varying: (),
            })
            .collect();
        let cells_a: Vec<S::Cell> = (0..g.triangles.len() * sides)
            .map(|_| S::new_cell())
            .collect();
        let cells_b: Vec<S::Cell> = (0..g.triangles.len() * sides)
            .map(|_| S::new_cell())
            .collect();
        let flat = |cells| FlatShader {
            context: &context,
            sink,
            cells,
            sides,
        };
        let (mut a, mut b) = (target(), target());
        rasterizer.draw(&unit, &g.triangles, &flat(&cells_a), clear, &mut a);
        rasterizer.draw(
            &unit,
            &g.triangles,
            &PerPixel(&flat(&cells_b)),
            clear,
            &mut b,
        );
        // Deferred (tiny-triangle scenes), the faces of each tile lit four
        // at a time: the forward pixels, also face by face through the
        // per-pixel deferred draw; a resolve that gives each face its
        // list neighbour's colour does not.
        let faces = FlatFaces {
            context: &context,
            sink,
        };
        let (mut c, mut d, mut e) = (target(), target(), target());
        rasterizer.draw_deferred_per_primitive(&g.clip, &g.triangles, &faces, clear, &mut c);
        let per_face = |_: u32, _: u32, v: &Visible| {
            let mut out = [clear];
            let winner = Winner {
                triangle: v.triangle,
                front_facing: v.front_facing,
            };
            faces.resolve_primitives(&[winner], &mut out);
            out[0]
        };
        rasterizer.draw_deferred(&g.clip, &g.triangles, &per_face, clear, &mut d);
        let neighbour = |winners: &[Winner], out: &mut [S::Pixel]| {
            let mut shifted = winners.to_vec();
            shifted.rotate_left(1);
            faces.resolve_primitives(&shifted, out);
        };
        rasterizer.draw_deferred_per_primitive(
            &g.clip,
            &g.triangles,
            &Shifted(neighbour),
            clear,
            &mut e,
        );
        assert_ne!(e, a, "a face mix-up is caught");
        pair(c, a.clone(), "deferred flat");
        pair(d, a.clone(), "deferred flat, face by face");
        pair(a, b, "flat");

        let phong = PhongResolve {
            context: &context,
            sink,
        };
        let (mut a, mut b) = (target(), target());
        rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &phong, clear, &mut a);
        rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &PerPixel(&phong), clear, &mut b);
        pair(a, b, "phong");
    }

    #[test]
    fn group_overrides_match_per_pixel_shading() {
        for encoding in [Encoding::Srgb, Encoding::Linear] {
            check(&Encoded(encoding), false, CullMode::None);
            check(&Encoded(encoding), true, CullMode::None);
        }
        check(&Encoded(Encoding::Srgb), true, CullMode::Front);
        check(&LinearSink, false, CullMode::Back);
        check(&LinearSink, true, CullMode::None);
    }

    /// Every vertex of `scene` in world space, computed here from the
    /// objects (not through `Geometry`): positions, unit normals, clip
    /// positions and the material index.
    fn reference_vertices(scene: &Scene, aspect: f32) -> Vec<(Vec3, Vec3, Vec4, usize)> {
        let clip_from_world = scene.camera.unwrap().clip_from_world(aspect);
        let mut out = Vec::new();
        for (index, object) in scene.objects.iter().enumerate() {
            let m = object.world_from_object;
            let normal_matrix = normal_from_object(m);
            let normals = object.mesh.normals().unwrap();
            for (&p, &n) in object.mesh.positions().iter().zip(normals) {
                let (p, n) = if m == Mat4::IDENTITY {
                    (p, n)
                } else {
                    (
                        m.transform_point3(p),
                        (normal_matrix * n).normalize_or_zero(),
                    )
                };
                out.push((p, n, clip_from_world * p.extend(1.0), index));
            }
        }
        out
    }

    fn bits3(c: impl IntoIterator<Item = Vec3>) -> Vec<[u32; 3]> {
        c.into_iter()
            .map(|v| v.to_array().map(f32::to_bits))
            .collect()
    }

    fn bits4(c: impl IntoIterator<Item = Vec4>) -> Vec<[u32; 4]> {
        c.into_iter()
            .map(|v| v.to_array().map(f32::to_bits))
            .collect()
    }

    #[test]
    fn fused_vertex_passes_are_the_lit_vertices() {
        let mut scene = scene();
        // A third object in world space already (no transform), so that
        // the merged list mixes transformed and untransformed spans.
        scene.objects.push(Object {
            name: "c".into(),
            mesh: shapes::uv_sphere(0.3, 7, 5),
            material: scene.objects[0].material,
            world_from_object: Mat4::IDENTITY,
        });
        let camera = scene.camera.unwrap();
        let aspect = 1.5;
        let reference = reference_vertices(&scene, aspect);
        let full = Geometry::build(&scene, &camera, aspect);
        let sources = Geometry::sources(&scene, &camera, aspect);
        // Odd vertex counts: groups of four straddle objects, and the last
        // group is short.
        assert!(sources.spans.iter().any(|s| s.end % 4 != 0));
        assert!(sources.clip.is_empty() && sources.world_position.is_empty());
        // The materialised arrays (Phong, adaptive) are the reference.
        assert_eq!(
            bits3(full.world_position.iter().copied()),
            bits3(reference.iter().map(|r| r.0))
        );
        assert_eq!(
            bits3(full.world_normal.iter().copied()),
            bits3(reference.iter().map(|r| r.1))
        );
        assert_eq!(
            bits4(full.clip.iter().copied()),
            bits4(reference.iter().map(|r| r.2))
        );
        for specular in [Specular::Reflect, Specular::Halfway] {
            let context = |geometry| ShadeContext {
                geometry,
                lights: &scene.lights,
                specular,
                eye: camera.eye,
                two_sided: true,
                flat_normal: FlatNormal::default(),
                normals: NormalInterpolation::Renormalize,
                tolerance_codes: 1.0,
                encoding: Encoding::Linear,
            };
            let context = context(&sources);
            let lit = |back: bool| -> Vec<Vec3> {
                reference
                    .iter()
                    .map(|&(p, n, _, m)| {
                        context.lit(&scene.objects[m].material, p, if back { -n } else { n })
                    })
                    .collect()
            };
            let (front, back) = (lit(false), lit(true));
            let two = context.gouraud_vertices(true, |f, b| (f, b));
            let one = context.gouraud_vertices(false, |f, _| f);
            assert_eq!(
                bits4(two.iter().map(|v| v.position)),
                bits4(reference.iter().map(|r| r.2))
            );
            assert_eq!(
                bits4(one.iter().map(|v| v.position)),
                bits4(reference.iter().map(|r| r.2))
            );
            assert_eq!(
                bits3(one.iter().map(|v| v.varying)),
                bits3(front.clone()),
                "{specular:?}"
            );
            assert_eq!(bits3(two.iter().map(|v| v.varying.0)), bits3(front.clone()));
            assert_eq!(bits3(two.iter().map(|v| v.varying.1)), bits3(back.clone()));
            // Negative test: the same colours one vertex off differ.
            assert_ne!(
                bits3(one[1..].iter().map(|v| v.varying)),
                bits3(front[..front.len() - 1].iter().copied())
            );
            assert_ne!(front, back);
        }
        // Flat's geometry: world arrays and rasterizer vertices.
        let flat = Geometry::for_flat(&scene, &camera, aspect);
        assert!(flat.clip.is_empty());
        assert_eq!(
            bits4(flat.flat_vertices.iter().map(|v| v.position)),
            bits4(reference.iter().map(|r| r.2))
        );
        assert_eq!(
            bits3(flat.world_position.iter().copied()),
            bits3(reference.iter().map(|r| r.0))
        );
        assert_eq!(
            bits3(flat.world_normal.iter().copied()),
            bits3(reference.iter().map(|r| r.1))
        );
        let context = ShadeContext {
            geometry: &flat,
            lights: &scene.lights,
            specular: Specular::default(),
            eye: camera.eye,
            two_sided: true,
            flat_normal: FlatNormal::default(),
            normals: NormalInterpolation::Renormalize,
            tolerance_codes: 1.0,
            encoding: Encoding::Linear,
        };
        for flat_normal in [FlatNormal::VertexMean, FlatNormal::Geometric] {
            let context = ShadeContext {
                flat_normal,
                ..context
            };
            for (t, &[a, b, c]) in flat.triangles.iter().enumerate() {
                let [a, b, c] = [a, b, c].map(|i| reference[i as usize]);
                let normal = match flat_normal {
                    FlatNormal::VertexMean => (a.1 + b.1 + c.1).normalize_or_zero(),
                    FlatNormal::Geometric => (b.0 - a.0).cross(c.0 - a.0).normalize_or_zero(),
                };
                let centroid = (a.0 + b.0 + c.0) / 3.0;
                for back in [false, true] {
                    let expected = context.lit(
                        &scene.objects[a.3].material,
                        centroid,
                        if back { -normal } else { normal },
                    );
                    let got = context.face_color(t as u32, back);
                    assert_eq!(bits3([got]), bits3([expected]), "triangle {t} back {back}");
                }
            }
        }
    }

    #[test]
    fn a_phong_run_mix_up_is_caught() {
        // Negative test: a Phong run resolved with its two halves' lanes
        // swapped differs from the per-pixel path, so the "phong"
        // comparison of `group_overrides_match_per_pixel_shading` can fail.
        struct Swapped<'a, 'g, 'x, S>(PhongResolve<'a, 'g, 'x, S>);
        impl<S: PixelSink> Resolve<S::Pixel> for Swapped<'_, '_, '_, S> {
            fn resolve(&self, x: u32, y: u32, v: &Visible) -> S::Pixel {
                self.0.resolve(x, y, v)
            }
            fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [S::Pixel]) {
                let mut swapped = *row;
                for vertex in &mut swapped.barycentric {
                    vertex.swap(0, 1);
                }
                self.0.resolve_row(x, y, &swapped, out);
            }
        }
        let scene = scene();
        let camera = scene.camera.unwrap();
        let geometry = Geometry::build(&scene, &camera, 1.5);
        let context = ShadeContext {
            geometry: &geometry,
            lights: &scene.lights,
            specular: Specular::default(),
            eye: camera.eye,
            two_sided: false,
            flat_normal: FlatNormal::default(),
            normals: NormalInterpolation::Renormalize,
            tolerance_codes: 1.0,
            encoding: Encoding::Linear,
        };
        let sink = Encoded(Encoding::Linear);
        let phong = || PhongResolve {
            context: &context,
            sink: &sink,
        };
        let rasterizer = Rasterizer::new(RasterConfig::default());
        let mut a = Buffer2d::new(150, 100, [0u8; 4]);
        let mut b = a.clone();
        let g = &geometry;
        rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &PerPixel(&phong()), [0; 4], &mut a);
        rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &Swapped(phong()), [0; 4], &mut b);
        let differ = a
            .as_slice()
            .iter()
            .zip(b.as_slice())
            .filter(|(x, y)| x != y)
            .count();
        assert!(differ > 1000, "{differ}");
    }

    /// [`FlatFaces`] on random winner lists (fixed seed: random faces of
    /// two objects with two materials, random facings, lengths that leave
    /// short and mixed-material groups) against the scalar per-face colour,
    /// one-sided and two-sided, both face normals, every sink; lanes taken
    /// in the wrong order are caught.
    #[test]
    fn flat_faces_are_the_scalar_face_colours() {
        fn check_faces<S: PixelSink>(sink: &S)
        where
            S::Pixel: PartialEq + std::fmt::Debug,
        {
            let scene = scene();
            let camera = scene.camera.unwrap();
            let geometry = Geometry::build(&scene, &camera, 1.5);
            let count = geometry.triangles.len() as u64;
            let mut state = 0x9e37_79b9_7f4a_7c15u64;
            let mut next = move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state
            };
            let (mut mixed, mut lists) = (0, 0);
            for two_sided in [false, true] {
                for flat_normal in [FlatNormal::VertexMean, FlatNormal::Geometric] {
                    let context = ShadeContext {
                        geometry: &geometry,
                        lights: &scene.lights,
                        specular: Specular::default(),
                        eye: camera.eye,
                        two_sided,
                        flat_normal,
                        normals: NormalInterpolation::Renormalize,
                        tolerance_codes: 1.0,
                        encoding: Encoding::Linear,
                    };
                    let faces = FlatFaces {
                        context: &context,
                        sink,
                    };
                    for _ in 0..200 {
                        let len = 1 + (next() % 13) as usize;
                        // Runs of one object with a chance of the other's.
                        let base = next() % count;
                        let winners: Vec<Winner> = (0..len)
                            .map(|_| {
                                let r = next();
                                let t = if r % 5 == 0 {
                                    next() % count
                                } else {
                                    (base + r % 40) % count
                                };
                                Winner {
                                    triangle: t as u32,
                                    front_facing: r & 64 != 0,
                                }
                            })
                            .collect();
                        let m = |w: &Winner| geometry.material_of_triangle(w.triangle) as *const _;
                        mixed += usize::from(winners.iter().any(|w| m(w) != m(&winners[0])));
                        lists += 1;
                        let expected: Vec<S::Pixel> = winners
                            .iter()
                            .map(|w| {
                                let back = two_sided && !w.front_facing;
                                sink.pixel(context.face_color(w.triangle, back))
                            })
                            .collect();
                        let mut got = vec![sink.pixel(Vec3::ZERO); len];
                        faces.resolve_primitives(&winners, &mut got);
                        assert_eq!(got, expected, "{two_sided} {flat_normal:?} {winners:?}");
                        if len > 1 && expected.iter().any(|p| *p != expected[0]) {
                            // Negative: the lanes rotated by one are caught.
                            got.rotate_left(1);
                            assert_ne!(got, expected);
                        }
                    }
                }
            }
            assert!(mixed > 50 && mixed < lists - 50, "{mixed} of {lists} mixed");
        }
        check_faces(&Encoded(Encoding::Srgb));
        check_faces(&Encoded(Encoding::Linear));
        check_faces(&LinearSink);
    }

    #[test]
    fn a_lane_mix_up_is_caught() {
        // Negative test: a Gouraud row that takes its lanes in the wrong
        // order differs from the per-pixel path, so the comparison above
        // can fail.
        struct Reversed<'a, S>(GouraudShader<'a, S>);
        impl<S: PixelSink> FragmentShader<Vec3, S::Pixel> for Reversed<'_, S> {
            fn shade(&self, f: &Fragment<Vec3>) -> Option<S::Pixel> {
                self.0.shade(f)
            }
            fn shade_row(&self, row: &FragmentRow<Vec3>, out: &mut [S::Pixel]) -> u8 {
                let mut written = 0;
                for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
                    if row.mask & (1 << k) != 0 {
                        *slot = self.0.0.pixel(row.varying(ROW_LANES - 1 - k));
                        written |= 1 << k;
                    }
                }
                written
            }
        }
        let sink = Encoded(Encoding::Linear);
        let vertices = [
            (Vec4::new(-0.9, -0.9, 0.0, 1.0), Vec3::X),
            (Vec4::new(0.9, -0.9, 0.0, 1.0), Vec3::Y),
            (Vec4::new(0.0, 0.9, 0.0, 1.0), Vec3::Z),
        ]
        .map(|(position, varying)| ClipVertex { position, varying });
        let rasterizer = Rasterizer::new(RasterConfig::default());
        let mut a = Buffer2d::new(64, 64, [0u8; 4]);
        let mut b = a.clone();
        rasterizer.draw(
            &vertices,
            &[[0, 1, 2]],
            &GouraudShader(&sink),
            [0; 4],
            &mut a,
        );
        rasterizer.draw(
            &vertices,
            &[[0, 1, 2]],
            &Reversed(GouraudShader(&sink)),
            [0; 4],
            &mut b,
        );
        assert_ne!(a, b);
    }
}
