//! Configuration enums, per-vertex input and per-pixel output types.

use glam::{Vec3, Vec4};

use crate::varying::Varying;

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

/// Lanes of a [`FragmentRow`].
pub const ROW_LANES: usize = 8;

/// The interpolation weights of the 8 lanes of a [`FragmentRow`], four
/// lanes per [`Vec4`]: `weights[i][h]` holds the weight of vertex `i` at
/// lanes `4h .. 4h + 4` (lane `k` is `weights[i][k / 4][k % 4]`).
pub type RowWeights = [[Vec4; 2]; 3];

/// How the lanes of a [`FragmentRow`] get their varyings.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RowVarying<V> {
    /// `weighted_sum(values, [w0[k], w1[k], w2[k]])` per lane (lane `k`
    /// of `w_i` is `weights[i][k / 4][k % 4]`).
    Interpolated { values: [V; 3], weights: RowWeights },
    /// One value for every lane ([`Interpolation::Flat`], or a zero-sized
    /// varying).
    Constant(V),
}

/// Up to [`ROW_LANES`] horizontally adjacent fragments of one primitive in
/// one pixel row: lane `k` is pixel `(x + k, y)`. Only the lanes set in
/// [`mask`](Self::mask) are fragments (covered, inside the target, and past
/// the depth test); the other lanes' values are unspecified (but finite or
/// not, never read by the default [`FragmentShader::shade_row`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FragmentRow<V> {
    /// Column of lane 0 (a multiple of 8).
    pub x: u32,
    /// Pixel row from the top.
    pub y: u32,
    /// Bit `k` set: lane `k` is a fragment.
    pub mask: u8,
    /// Window depth of every lane (the same bits a [`Fragment`] gets).
    pub depth: [f32; ROW_LANES],
    /// Index of the triangle in the submitted triangle list.
    pub triangle: u32,
    /// Whether the triangle faces the viewer.
    pub front_facing: bool,
    varying: RowVarying<V>,
}

impl<V: Varying> FragmentRow<V> {
    /// A row whose lanes interpolate `values` with per-lane `weights`
    /// (see [`RowWeights`]).
    pub(crate) fn interpolated(
        x: u32,
        y: u32,
        mask: u8,
        depth: [f32; ROW_LANES],
        triangle: u32,
        front_facing: bool,
        values: [V; 3],
        weights: RowWeights,
    ) -> FragmentRow<V> {
        FragmentRow {
            x,
            y,
            mask,
            depth,
            triangle,
            front_facing,
            varying: RowVarying::Interpolated { values, weights },
        }
    }

    /// A row whose lanes all carry `value`.
    pub(crate) fn constant(
        x: u32,
        y: u32,
        mask: u8,
        depth: [f32; ROW_LANES],
        triangle: u32,
        front_facing: bool,
        value: V,
    ) -> FragmentRow<V> {
        FragmentRow {
            x,
            y,
            mask,
            depth,
            triangle,
            front_facing,
            varying: RowVarying::Constant(value),
        }
    }

    /// Lane `k`'s varying: bit for bit what [`Fragment::varying`] would be.
    ///
    /// # Panics
    /// If `k >= ROW_LANES`.
    #[inline(always)]
    pub fn varying(&self, k: usize) -> V {
        match &self.varying {
            RowVarying::Interpolated { values, weights } => {
                let (h, j) = (k / 4, k % 4);
                V::weighted_sum(
                    *values,
                    [weights[0][h][j], weights[1][h][j], weights[2][h][j]],
                )
            }
            RowVarying::Constant(v) => *v,
        }
    }

    /// The three per-vertex values and the per-lane weights, when the
    /// varyings are interpolated (for shaders that interpolate four lanes
    /// at a time themselves: lane `k` is `weighted_sum(values, [w[0][h][j],
    /// w[1][h][j], w[2][h][j]])` with `h = k / 4`, `j = k % 4`, see
    /// [`RowWeights`]); `None` when every lane carries
    /// [`varying(0)`](Self::varying).
    #[inline(always)]
    pub fn interpolation(&self) -> Option<(&[V; 3], &RowWeights)> {
        match &self.varying {
            RowVarying::Interpolated { values, weights } => Some((values, weights)),
            RowVarying::Constant(_) => None,
        }
    }

    /// Lane `k` as a [`Fragment`].
    #[inline(always)]
    pub fn fragment(&self, k: usize) -> Fragment<V> {
        Fragment {
            x: self.x + k as u32,
            y: self.y,
            depth: self.depth[k],
            varying: self.varying(k),
            triangle: self.triangle,
            front_facing: self.front_facing,
        }
    }
}

/// The per-fragment stage: a colour, or `None` to discard the fragment
/// (a discarded fragment writes neither colour nor depth).
pub trait FragmentShader<V, P>: Sync {
    /// `true` promises that [`shade`](Self::shade) (and
    /// [`shade_row`](Self::shade_row)) never discards and that a fragment's
    /// pixel depends on nothing but the fragment. The rasterizer may then
    /// draw a tile's primitives out of submission order (with `Less` or
    /// `Greater` and depth writes: front faces first, then back faces, ties
    /// in depth still won by the earlier submission), so that fewer
    /// fragments are shaded and then overdrawn: the same image, fewer
    /// shader calls. Default `false` (every fragment that passes the depth
    /// test in submission order is shaded).
    const ORDER_FREE: bool = false;

    /// Shades one fragment.
    fn shade(&self, fragment: &Fragment<V>) -> Option<P>;

    /// `true`: the rasterizer asks [`primitive_pixel`](Self::primitive_pixel)
    /// (default `false`: it never does, and carries no test for it in its
    /// per-row loop).
    const PRIMITIVE_PIXEL: bool = false;

    /// The pixel of every fragment of triangle `triangle` with facing
    /// `front_facing`, when it depends on nothing else (flat shading's face
    /// colour): `Some(p)` promises that [`shade`](Self::shade) and
    /// [`shade_row`](Self::shade_row) would give `p` for each such fragment
    /// and never discard one. The rasterizer then stores `p` without
    /// calling them: with [`PRIMITIVE_PIXEL`](Self::PRIMITIVE_PIXEL) set, it
    /// asks once per primitive and tile, at the first fragment that passes
    /// the depth test there (a primitive with none is never asked). `None`
    /// (the default): no promise, every fragment goes to `shade` /
    /// `shade_row`.
    #[inline(always)]
    fn primitive_pixel(&self, triangle: u32, front_facing: bool) -> Option<P> {
        let _ = (triangle, front_facing);
        None
    }

    /// Shades the fragments of one [`FragmentRow`]: for every lane `k` in
    /// `row.mask`, writes `out[k]` (unless it discards) and sets bit `k` of
    /// the returned mask; lanes outside `row.mask` must be left alone.
    /// `out` starts at pixel `row.x`; it may be shorter than [`ROW_LANES`]
    /// at the right edge of the target, but always covers the lanes in
    /// `row.mask`.
    ///
    /// The rasterizer calls this for runs of 8 aligned pixels of larger
    /// primitives and [`shade`](Self::shade) for the rest. The default calls
    /// `shade` per lane; an override must give the same pixels (it exists to
    /// do the work of several lanes at once).
    #[inline(always)]
    fn shade_row(&self, row: &FragmentRow<V>, out: &mut [P]) -> u8
    where
        V: Varying,
    {
        let mut written = 0u8;
        if row.mask == 0xff
            && let Some(out) = out.get_mut(..ROW_LANES)
        {
            // Every lane covered: the same calls in the same order, without
            // a test per lane.
            for (k, slot) in out.iter_mut().enumerate() {
                if let Some(c) = self.shade(&row.fragment(k)) {
                    *slot = c;
                    written |= 1 << k;
                }
            }
            return written;
        }
        for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
            if row.mask & (1 << k) != 0
                && let Some(c) = self.shade(&row.fragment(k))
            {
                *slot = c;
                written |= 1 << k;
            }
        }
        written
    }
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

/// Up to [`ROW_LANES`] horizontally adjacent pixels of a deferred resolve in
/// structure-of-arrays form: lane `k` is pixel `(x + k, y)` of
/// [`Resolve::resolve_row`], with `x` a multiple of 8.
///
/// Only the lanes set in [`mask`](Self::mask) are covered; every other lane
/// holds a copy of some covered lane's values (so all lanes are finite,
/// valid barycentrics of a real triangle, and a lane-parallel consumer may
/// compute them and drop the result). Lane `k` in `mask` is bit for bit the
/// [`Visible`] that [`visible`](Self::visible) returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibleRow {
    /// Bit `k` set: lane `k` is covered (has a nearest triangle).
    pub mask: u8,
    /// Whether every covered lane has the same primitive, so every lane,
    /// covered or not, holds its triangle and facing. `false` does not mean
    /// the triangles differ: the pieces of a clipped triangle are separate
    /// primitives.
    pub one_triangle: bool,
    /// [`Visible::triangle`] per lane.
    pub triangle: [u32; ROW_LANES],
    /// [`Visible::barycentric`] per lane, four lanes per [`Vec4`]:
    /// `barycentric[i][k / 4][k % 4]` is the weight of vertex `i` at lane
    /// `k` (the layout of [`RowWeights`]); zero in every lane when the
    /// resolve stage does not read them ([`Resolve::reads_barycentrics`]).
    pub barycentric: RowWeights,
    /// [`Visible::depth`] per lane (`0.0` in every lane when the resolve
    /// stage does not read it: [`Resolve::reads_depth`]).
    pub depth: [f32; ROW_LANES],
    /// Bit `k` set: lane `k`'s triangle faces the viewer
    /// ([`Visible::front_facing`]).
    pub front_facing: u8,
}

impl VisibleRow {
    /// Lane `k` as a [`Visible`].
    ///
    /// # Panics
    /// If `k >= ROW_LANES`.
    #[inline(always)]
    pub fn visible(&self, k: usize) -> Visible {
        let (h, j) = (k / 4, k % 4);
        let b = &self.barycentric;
        Visible {
            triangle: self.triangle[k],
            barycentric: Vec3::new(b[0][h][j], b[1][h][j], b[2][h][j]),
            depth: self.depth[k],
            front_facing: self.front_facing & (1 << k) != 0,
        }
    }

    /// Lanes `4h .. 4h + 4` (`h` is 0 or 1) as the groups of
    /// [`Resolve::resolve_x4`]: `Some` exactly for the covered lanes.
    ///
    /// # Panics
    /// If `h > 1`.
    #[inline(always)]
    pub fn quad(&self, h: usize) -> [Option<Visible>; 4] {
        let mut lanes = [None; 4];
        for (j, lane) in lanes.iter_mut().enumerate() {
            let k = 4 * h + j;
            if self.mask & (1 << k) != 0 {
                *lane = Some(self.visible(k));
            }
        }
        lanes
    }
}

/// The resolve stage of [`Rasterizer::draw_deferred_x4`](crate::Rasterizer::draw_deferred_x4):
/// one pixel from its nearest triangle, and optionally four or eight at
/// once.
pub trait Resolve<P>: Sync {
    /// The pixel `(x, y)` from its nearest triangle.
    fn resolve(&self, x: u32, y: u32, visible: &Visible) -> P;

    /// Whether this stage reads [`Visible::depth`] / [`VisibleRow::depth`]
    /// (default `true`). A stage that returns `false` gets `0.0` there in
    /// [`resolve_row`](Self::resolve_row)'s runs (and the rasterizer skips
    /// fetching or evaluating the depth); every other field is unchanged.
    #[inline(always)]
    fn reads_depth(&self) -> bool {
        true
    }

    /// Whether this stage reads [`Visible::barycentric`] /
    /// [`VisibleRow::barycentric`] (default `true`). A stage that returns
    /// `false` (one value per triangle, such as flat shading) gets zero
    /// weights there in [`resolve_row`](Self::resolve_row)'s runs, and the
    /// rasterizer neither sets up the winning primitives' interpolation nor
    /// evaluates it; every other field is unchanged.
    #[inline(always)]
    fn reads_barycentrics(&self) -> bool {
        true
    }

    /// Four horizontally adjacent pixels `(x + k, y)`, `k < 4`: writes
    /// `out[k]` for every lane whose `visible[k]` is `Some` and leaves the
    /// others alone (they are background). `out` may be shorter than 4 at
    /// the right edge of the target; it covers every `Some` lane. The
    /// default calls [`resolve`](Self::resolve) per lane; an override must
    /// give the same pixels.
    #[inline(always)]
    fn resolve_x4(&self, x: u32, y: u32, visible: &[Option<Visible>; 4], out: &mut [P]) {
        for (k, slot) in out.iter_mut().enumerate().take(4) {
            if let Some(v) = &visible[k] {
                *slot = self.resolve(x + k as u32, y, v);
            }
        }
    }

    /// Eight horizontally adjacent pixels `(x + k, y)`, `k < 8`, `x` a
    /// multiple of 8, with at least one covered lane: writes `out[k]` for
    /// every lane in `row.mask` and leaves the others alone (the rasterizer
    /// has written the background there). `out` may be shorter than 8 at
    /// the right edge of the target; it covers every covered lane.
    ///
    /// This is what the rasterizer calls. The default hands each half with
    /// a covered lane to [`resolve_x4`](Self::resolve_x4) (left half first,
    /// `out` cut to at most 4 pixels): the calls the four-pixel groups have
    /// always had. An override must give the same pixels as `resolve` per
    /// lane (it exists to skip the conversion to [`Visible`]s and work on
    /// all lanes at once).
    #[inline(always)]
    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [P]) {
        for h in 0..2 {
            if (row.mask >> (4 * h)) & 0xf == 0 {
                continue;
            }
            let start = 4 * h;
            let end = (start + 4).min(out.len());
            if start >= end {
                break;
            }
            self.resolve_x4(x + start as u32, y, &row.quad(h), &mut out[start..end]);
        }
    }
}

impl<P, F> Resolve<P> for F
where
    F: Fn(u32, u32, &Visible) -> P + Sync,
{
    #[inline(always)]
    fn resolve(&self, x: u32, y: u32, visible: &Visible) -> P {
        self(x, y, visible)
    }
}

/// A primitive that is the nearest one at some pixel of a tile, as
/// [`Rasterizer::draw_deferred_per_primitive`](crate::Rasterizer::draw_deferred_per_primitive)
/// hands it to its [`PrimitiveResolve`] stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Winner {
    /// Index of the triangle in the submitted triangle list
    /// ([`Visible::triangle`] of its pixels).
    pub triangle: u32,
    /// Whether the triangle faces the viewer ([`Visible::front_facing`]).
    pub front_facing: bool,
}

/// The resolve stage of
/// [`Rasterizer::draw_deferred_per_primitive`](crate::Rasterizer::draw_deferred_per_primitive):
/// one value per visible primitive, which every pixel it is nearest at gets.
pub trait PrimitiveResolve<P>: Sync {
    /// Writes `out[i]`, the pixel of `winners[i]`, for every `i`
    /// (`out.len() == winners.len()`). The value must be a function of the
    /// winner alone (its triangle and facing): a primitive visible in
    /// several tiles is resolved once per tile, and the pieces of a clipped
    /// triangle once each.
    fn resolve_primitives(&self, winners: &[Winner], out: &mut [P]);
}

impl<P, F> PrimitiveResolve<P> for F
where
    F: Fn(&Winner) -> P + Sync,
{
    #[inline(always)]
    fn resolve_primitives(&self, winners: &[Winner], out: &mut [P]) {
        for (slot, winner) in out.iter_mut().zip(winners) {
            *slot = self(winner);
        }
    }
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
