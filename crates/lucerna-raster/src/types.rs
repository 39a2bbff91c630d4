//! Configuration enums, per-vertex input and per-pixel output types.

use glam::{Vec3, Vec4};

/// One vertex in homogeneous clip space with its attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex<V> {
    /// Clip-space position `(x, y, z, w)`; NDC = `xyz / w`, OpenGL convention
    /// by default (see [`ClipDepth`]).
    pub position: Vec4,
    /// The attributes interpolated across the triangle.
    pub varying: V,
}

/// Which triangles are discarded by their facing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CullMode {
    /// Draw both faces.
    #[default]
    None,
    /// Discard back-facing triangles.
    Back,
    /// Discard front-facing triangles.
    Front,
}

/// Which winding (in NDC, y up, as seen on screen) is the front face.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FrontFace {
    /// Counter-clockwise on screen is front (OpenGL's default).
    #[default]
    CounterClockwise,
    /// Clockwise on screen is front.
    Clockwise,
}

/// The depth comparison: a fragment passes when `fragment_depth OP stored_depth`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DepthTest {
    /// `<` (the usual choice with depth cleared to 1).
    #[default]
    Less,
    /// `<=`.
    LessEqual,
    /// `>` (reversed-Z: [`ClipDepth::ZeroToOne`], clear to 0).
    Greater,
    /// `>=`.
    GreaterEqual,
    /// Every fragment passes.
    Always,
}

impl DepthTest {
    /// Whether a fragment at `depth` passes against the `stored` value.
    #[inline(always)]
    pub fn passes(self, depth: f32, stored: f32) -> bool {
        match self {
            DepthTest::Less => depth < stored,
            DepthTest::LessEqual => depth <= stored,
            DepthTest::Greater => depth > stored,
            DepthTest::GreaterEqual => depth >= stored,
            DepthTest::Always => true,
        }
    }
}

/// The clip-space depth range, and so the depth written to the depth buffer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ClipDepth {
    /// OpenGL: visible `-w <= z <= w`, depth = `z / w * 0.5 + 0.5`.
    #[default]
    NegativeOneToOne,
    /// Direct3D / Vulkan / reversed-Z: visible `0 <= z <= w`, depth = `z / w`.
    ZeroToOne,
}

/// How varyings are interpolated across a triangle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Perspective-correct (linear in clip space, `attribute / w` with `1 / w`).
    #[default]
    Perspective,
    /// Affine in screen space (GLSL `noperspective`); wrong for 3D surfaces
    /// seen in perspective, kept for screen-space effects and comparisons.
    NoPerspective,
    /// No interpolation: the provoking vertex's value everywhere (GLSL `flat`).
    Flat,
}

/// Which vertex of a triangle supplies [`Interpolation::Flat`] varyings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ProvokingVertex {
    /// The triangle's first vertex (Vulkan's default).
    #[default]
    First,
    /// The triangle's last vertex (OpenGL's default).
    Last,
}

/// Fixed-function state of a [`Rasterizer`](crate::Rasterizer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RasterConfig {
    /// Face culling.
    pub cull: CullMode,
    /// Which winding is front.
    pub front_face: FrontFace,
    /// Depth comparison.
    pub depth_test: DepthTest,
    /// Whether passing fragments write their depth.
    pub depth_write: bool,
    /// The depth every tile starts from in [`Rasterizer::draw`](crate::Rasterizer::draw)
    /// and the deferred modes (1.0 for `Less`; 0.0 for reversed-Z).
    pub clear_depth: f32,
    /// Clip-space depth convention.
    pub clip_depth: ClipDepth,
    /// Varying interpolation.
    pub interpolation: Interpolation,
    /// Provoking vertex for flat interpolation.
    pub provoking_vertex: ProvokingVertex,
}

impl Default for RasterConfig {
    /// No culling, counter-clockwise front, `Less` with depth writes, clear
    /// depth 1.0, OpenGL depth range, perspective-correct, first provoking vertex.
    fn default() -> Self {
        RasterConfig {
            cull: CullMode::None,
            front_face: FrontFace::CounterClockwise,
            depth_test: DepthTest::Less,
            depth_write: true,
            clear_depth: 1.0,
            clip_depth: ClipDepth::NegativeOneToOne,
            interpolation: Interpolation::Perspective,
            provoking_vertex: ProvokingVertex::First,
        }
    }
}

/// One covered pixel that passed the depth test, handed to a [`FragmentShader`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment<V> {
    /// Pixel column (its centre is at `x + 0.5`).
    pub x: u32,
    /// Pixel row from the top (its centre is at `y + 0.5`).
    pub y: u32,
    /// Window depth in `[0, 1]`.
    pub depth: f32,
    /// The interpolated varyings.
    pub varying: V,
    /// Index of the triangle in the submitted triangle list.
    pub triangle: u32,
    /// Whether the triangle faces the viewer (per [`FrontFace`]).
    pub front_facing: bool,
}

/// The per-fragment stage: a colour, or `None` to discard the fragment
/// (a discarded fragment writes neither colour nor depth).
pub trait FragmentShader<V, P>: Sync {
    /// Shades one fragment.
    fn shade(&self, fragment: &Fragment<V>) -> Option<P>;
}

impl<V, P, F> FragmentShader<V, P> for F
where
    F: Fn(&Fragment<V>) -> Option<P> + Sync,
{
    #[inline(always)]
    fn shade(&self, fragment: &Fragment<V>) -> Option<P> {
        self(fragment)
    }
}

/// The nearest triangle at one pixel (visibility / deferred mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Visible {
    /// Index of the triangle in the submitted triangle list.
    pub triangle: u32,
    /// Perspective-correct barycentrics of the pixel centre with respect to
    /// the original triangle's three vertices (also after clipping); they sum
    /// to one, up to rounding.
    pub barycentric: Vec3,
    /// Window depth in `[0, 1]`.
    pub depth: f32,
    /// Whether the triangle faces the viewer.
    pub front_facing: bool,
}

/// Counters of one draw call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct DrawStats {
    /// Triangles in the submitted list.
    pub triangles_submitted: u64,
    /// Triangles that produced no primitive: culled by facing, outside the
    /// view volume, degenerate after snapping (zero area), non-finite, or
    /// with an out-of-range vertex index.
    pub triangles_culled: u64,
    /// Triangles that had to be clipped (near/far plane or guard band).
    pub triangles_clipped: u64,
    /// Fragment-shader (or `resolve`) calls.
    pub fragments_shaded: u64,
}
