//! The result of one render: the encoded image, optionally the linear frame,
//! and where the time went.

use glam::Vec3;
use lucerna_raster::Buffer2d;

use crate::Encoding;

/// Wall-clock milliseconds per stage of one frame.
///
/// The fragment stage is fused with rasterization: lighting per pixel
/// (Phong), the lazily computed face colours (flat) and the 8-bit encoding
/// all run inside the rasterizer's tile loop, so their time is part of
/// `raster_ms`. `shade_ms` is the lighting that runs as a separate pass
/// (Gouraud's per-vertex lighting, adaptive's vertex lighting and
/// per-triangle decisions); it is 0 for flat and Phong. Gouraud transforms
/// and lights each vertex in one fused pass, counted in `shade_ms` (its
/// `vertex_ms` is only the merging of the objects' triangle lists).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    /// Vertex stage: world positions and normals, clip-space positions,
    /// merging all objects into one triangle list (Gouraud: the merging
    /// only; its vertex transforms are in `shade_ms`).
    pub vertex_ms: f64,
    /// The draw call: binning, rasterization, depth test and the fused
    /// fragment stage (see the type's docs).
    pub raster_ms: f64,
    /// Lighting that runs outside the draw call (Gouraud: per vertex).
    pub shade_ms: f64,
    /// Supersampling resolve (box filter in linear light); 0 without SSAA.
    pub resolve_ms: f64,
    /// Encoding a linear frame to 8 bits; 0 when the fragment stage writes
    /// the 8-bit pixels directly.
    pub encode_ms: f64,
}

impl StageTimings {
    /// The sum of all stages: the frame time.
    #[must_use]
    pub fn total_ms(&self) -> f64 {
        self.vertex_ms + self.raster_ms + self.shade_ms + self.resolve_ms + self.encode_ms
    }
}

/// One rendered frame. [`Frame::default`] is an empty frame (0 × 0), e.g.
/// to start a [`crate::render_into`] loop from.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Opaque RGBA8 pixels (alpha 255), row by row from the top, in the
    /// requested [`crate::Encoding`].
    pub pixels: Vec<[u8; 4]>,
    /// The transfer curve `pixels` were encoded with.
    pub encoding: Encoding,
    /// The linear-light frame (clamped to [0, 1] per sample, after the
    /// supersampling resolve), when it was computed: with `ssaa > 1` or from
    /// [`crate::render_linear`].
    pub linear: Option<Buffer2d<Vec3>>,
    /// Per-stage wall-clock times.
    pub timings: StageTimings,
    /// [`crate::Method::Adaptive`] only: how many of the triangles it
    /// decided (those with a visible sample; the method decides a triangle
    /// at its first visible pixel) it gave flat, Gouraud and Phong shading,
    /// in that order. They sum to the number of triangles with a visible
    /// sample, not to the scene's triangle count. `None` for the other
    /// methods.
    pub adaptive_counts: Option<[u64; 3]>,
}

impl Frame {
    /// The pixels as packed RGBA8 bytes.
    #[must_use]
    pub fn rgba8_bytes(&self) -> Vec<u8> {
        self.pixels.iter().flatten().copied().collect()
    }

    /// The pixels as packed RGB8 bytes (alpha dropped).
    #[must_use]
    pub fn rgb8_bytes(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    }

    /// The pixel at (x, y), y = 0 the top row.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}
